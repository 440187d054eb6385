// hyperppo_quadrotor — the main job (seed 000 §IV-B/IV-D): HyperPPO over the 2800-architecture
// space on the Bullet Crazyflie quadrotor, then every architecture evaluated, the max / 90 / 80 /
// 70 / 60 / 50 % architectures picked, plots drawn and the 80 % policy exported as a C header.
//   hyperppo_quadrotor                      # defaults: static goal, CSD, fits ~30 min on 2 cores
//   hyperppo_quadrotor --scenario mix --std vsd --steps 50000000 --out runs/mix
// Outputs in --out: config.json, train.csv, curve.csv (probe-set max/90/80 over training),
// architectures.csv, survival.csv, pareto.csv, results.json, trajectory_80.csv, *.png (gnuplot),
// policy_80.h, checkpoint.ckpt (resume with --resume).
// Data-parallel over MPI, unchanged: `mpirun -np 2 hyperppo_quadrotor --threads 1` (each rank
// steps --envs environments of its own; --steps counts all ranks; rank 0 writes the outputs; the
// evaluation of all architectures is split across ranks).

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numeric>
#include <string>
#include <vector>

#include "../common/communicator.hpp"
#include "../common/search_results.hpp"
#include "nasrl/arch/search_space.hpp"
#include "nasrl/core/communicator.hpp"
#include "nasrl/deploy/c_header.hpp"
#include "nasrl/env/bullet/quadrotor.hpp"
#include "nasrl/eval/distributed.hpp"
#include "nasrl/eval/evaluate.hpp"
#include "nasrl/eval/selection.hpp"
#include "nasrl/rl/config_json.hpp"
#include "nasrl/rl/hyper_ppo.hpp"
#include "nasrl/rl/ppo.hpp"

namespace fs = std::filesystem;
using namespace nasrl;
using Quad = env::bullet::Quadrotor;

namespace {

struct Options {
  long steps = 12'000'000;
  std::string scenario = "static_goal";
  std::string out = "out/hyperppo_quadrotor";
  std::string resume;
  std::string config_json;
  int eval_episodes = 2;
  int confirm_episodes = 100;  // for the max / 90 % / 80 % picks after selection
  int eval_envs = 256;
  int probe_archs = 8;
  int probe_every = 40;  // iterations
  bool baseline = false;
  std::vector<long> baseline_hidden = {64, 64};
};

env::bullet::QuadrotorConfig quad_config(const std::string& scenario) {
  if (scenario == "mix") return {};  // HyperPPO's even mixture of the four scenarios
  for (auto s : env::bullet::all_scenarios)
    if (scenario == env::bullet::scenario_name(s)) return env::bullet::QuadrotorConfig::only(s);
  core::fail("--scenario '", scenario,
             "' is unknown, expected static_goal, dynamic_goal, lissajous, bezier or mix");
}

// Quadrotor metrics per evaluation episode: the distance to the goal over the last 5 s
// (500 control steps) and whether it touched the floor.
std::map<std::string, double> quad_metrics(const std::vector<env::bullet::QuadrotorInfo>& infos) {
  return {{"distance_last_5s",
           eval::tail_mean(infos, 500, [](const auto& i) { return i.distance_to_goal; })},
          {"crash", infos.back().crashed ? 1.0 : 0.0}};
}

void run_gnuplot(const fs::path& script) {
  if (std::system("command -v gnuplot > /dev/null 2>&1") != 0) {
    std::cerr << "note: gnuplot not found, " << script << " not drawn\n";
    return;
  }
  const std::string command = "gnuplot '" + script.string() + "'";
  if (std::system(command.c_str()) != 0) std::cerr << "note: gnuplot failed on " << script << "\n";
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  core::require(static_cast<bool>(out), "cannot write '", path.string(), "'");
  out << text;
}

void plot_all(const fs::path& out, bool have_curve) {
  const std::string dir = out.string();
  if (have_curve) {
    write_text(out / "curve.gp",
               "set terminal pngcairo size 1100,420\nset output '" + dir +
                   "/learning_curve.png'\nset datafile separator ','\nset multiplot layout 1,2\n"
                   "set xlabel 'env steps'\nset ylabel 'mean return (probe set)'\nset key bottom "
                   "right\nplot '" +
                   dir +
                   "/curve.csv' every ::1 using 1:2 with lines title 'max', '' every ::1 "
                   "using 1:4 with lines title '90 %', '' every ::1 using 1:6 with lines "
                   "title '80 %'\nset ylabel 'parameters'\nset logscale y\nplot '" +
                   dir +
                   "/curve.csv' every ::1 using 1:3 with lines title 'max', '' every ::1 "
                   "using 1:5 with lines title '90 %', '' every ::1 using 1:7 with lines "
                   "title '80 %'\nunset multiplot\n");
    run_gnuplot(out / "curve.gp");
  }
  write_text(out / "survival.gp",
             "set terminal pngcairo size 700,450\nset output '" + dir +
                 "/survival.png'\nset datafile separator ','\nset xlabel 'mean return x'\n"
                 "set ylabel 'architectures with return >= x'\nplot '" +
                 dir + "/survival.csv' every ::1 using 1:2 with lines lw 2 notitle\n");
  run_gnuplot(out / "survival.gp");
  write_text(out / "pareto.gp",
             "set terminal pngcairo size 700,450\nset output '" + dir +
                 "/pareto.png'\nset datafile separator ','\nset logscale x\nset xlabel "
                 "'parameters'\nset ylabel 'mean return'\nplot '" +
                 dir +
                 "/architectures.csv' every ::1 using 3:4 with points pt 7 ps 0.3 title "
                 "'all architectures', '" +
                 dir +
                 "/pareto.csv' every ::1 using 3:4 with linespoints lw 2 title 'Pareto front'\n");
  run_gnuplot(out / "pareto.gp");
  write_text(out / "trajectory.gp",
             "set terminal pngcairo size 700,600\nset output '" + dir +
                 "/trajectory_80.png'\nset datafile separator ','\nset xlabel 'x'\nset ylabel "
                 "'y'\nset zlabel 'z'\nsplot '" +
                 dir +
                 "/trajectory_80.csv' every ::1 using 2:3:4 with lines lw 2 title '80 % "
                 "policy', '' every ::1 using 5:6:7 with lines dt 2 title 'goal'\n");
  run_gnuplot(out / "trajectory.gp");
}

// One episode of a policy on a fresh quadrotor; rows: t, position, goal.
void record_trajectory(const nn::DynamicMlp<float, nn::Relu>& estimated,
                       const rl::RunningNorm<Quad::obs_dim>& obs_norm,
                       const env::bullet::QuadrotorConfig& config, std::uint64_t seed,
                       const fs::path& path) {
  nn::DynamicMlp<float, nn::Relu> policy = estimated;
  Quad quad(config);
  auto obs = quad.reset(seed);
  Batch<float, Quad::obs_dim> x(Quad::obs_dim, 1);
  std::ofstream csv(path);
  csv << "t,x,y,z,goal_x,goal_y,goal_z\n";
  for (int t = 0; t < quad.max_episode_steps(); ++t) {
    obs_norm.normalize(obs, x);
    const auto step = quad.step(policy.forward(x).col(0).cast<double>());
    const Eigen::Vector3d p = quad.position(), g = quad.goal();
    csv << (t + 1) * Quad::control_dt << ',' << p.x() << ',' << p.y() << ',' << p.z() << ','
        << g.x() << ',' << g.y() << ',' << g.z() << '\n';
    obs = step.observation;
    if (step.terminated || step.truncated) break;
  }
}

}  // namespace

int main(int argc, char** argv) {
  nasrl_examples::JobCommunicator job(argc, argv);
  core::Communicator& comm = job.get();
  const bool root = comm.is_root();
  rl::PpoConfig config;
  config.num_envs = 128;
  config.rollout_steps = 64;
  config.env_threads = 2;
  config.meta_batch = 16;
  config.checkpoint_every = 100;  // a HyperPPO checkpoint is ~100 MB (GHN + Adam moments)
  Options options;
  // Training episodes end (truncated, bootstrapped) after this many seconds; evaluation keeps the
  // 15 s episode. With 15 s episodes the early crash leaves >90 % of the samples on the floor and
  // only ~5 episode starts per iteration, and PPO did not learn to hover in 6 M steps; with 2 s
  // it hovers after ~2 M.
  double train_episode_seconds = 2.0;
  // --config gives the base values; every flag on the command line then overrides its field.
  for (int i = 1; i + 1 < argc; ++i)
    if (std::string(argv[i]) == "--config") options.config_json = argv[i + 1];
  try {
    if (!options.config_json.empty()) config = rl::load_config(options.config_json, config);
  } catch (const std::exception& error) {
    if (comm.size() > 1) comm.abort(error.what());
    std::cerr << "hyperppo_quadrotor: " << error.what() << "\n";
    return 1;
  }

  CLI::App app{
      "HyperPPO on the Bullet quadrotor: train every architecture of the search space, "
      "evaluate all, pick the smallest good ones, export the 80 % policy."};
  app.add_option("--steps", options.steps, "environment steps of training")->capture_default_str();
  app.add_option("--scenario", options.scenario,
                 "static_goal, dynamic_goal, lissajous, bezier, or mix (all four)")
      ->capture_default_str();
  app.add_option("--out", options.out, "output folder")->capture_default_str();
  app.add_option("--config", options.config_json, "PpoConfig JSON (flags below override it)");
  app.add_option("--resume", options.resume, "continue from this checkpoint");
  app.add_option("--seed", config.seed, "seed of everything")->capture_default_str();
  app.add_option("--envs", config.num_envs, "parallel environments")->capture_default_str();
  app.add_option("--threads", config.env_threads, "environment threads")->capture_default_str();
  app.add_option("--rollout", config.rollout_steps, "steps per env per iteration")
      ->capture_default_str();
  app.add_option("--meta-batch", config.meta_batch, "architectures per iteration")
      ->capture_default_str();
  app.add_option("--epochs", config.epochs, "epochs per iteration")->capture_default_str();
  app.add_option("--minibatches", config.minibatches, "minibatches per epoch")
      ->capture_default_str();
  app.add_option("--lr", config.learning_rate, "initial learning rate")->capture_default_str();
  app.add_option("--gamma", config.gamma, "discount")->capture_default_str();
  app.add_option("--entropy-coef", config.entropy_coef, "entropy bonus")->capture_default_str();
  app.add_option("--initial-log-std", config.initial_log_std, "initial policy log-std")
      ->capture_default_str();
  std::string std_mode = rl::to_string(config.std_mode);
  std::string sampler = rl::sampling_mode_name(config.sampler);
  app.add_option("--std", std_mode, "csd (shared log-std) or vsd (one per architecture)")
      ->capture_default_str();
  app.add_option("--sampler", sampler, "biased, uniform or sequential")->capture_default_str();
  app.add_option("--eval-episodes", options.eval_episodes, "episodes per architecture")
      ->capture_default_str();
  app.add_option("--confirm-episodes", options.confirm_episodes,
                 "episodes that re-evaluate the max / 90 % / 80 % picks")
      ->capture_default_str();
  app.add_option("--eval-envs", options.eval_envs, "environments of the evaluation")
      ->capture_default_str();
  app.add_option("--probe-archs", options.probe_archs,
                 "architectures evaluated during training for the learning curve (0 = none)")
      ->capture_default_str();
  app.add_option("--probe-every", options.probe_every, "iterations between probe evaluations")
      ->capture_default_str();
  app.add_option("--train-episode-seconds", train_episode_seconds,
                 "length of training episodes (evaluation episodes stay 15 s)")
      ->capture_default_str();
  app.add_flag("--baseline", options.baseline, "also train regular PPO with the same env steps");
  app.add_option("--baseline-hidden", options.baseline_hidden, "hidden widths of the baseline")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  try {
    config.std_mode = rl::std_mode_from_string(std_mode);
    config.sampler = arch::parse_sampling_mode(sampler);
    const fs::path out = options.out;
    if (root) fs::create_directories(out);
    config.csv_log = (out / "train.csv").string();
    config.checkpoint = (out / "checkpoint.ckpt").string();
    if (root) rl::save_config(config, out / "config.json");
    const auto quad = quad_config(options.scenario);

    const auto space = arch::SearchSpace::mlp();
    if (root)
      std::cerr << "hyperppo_quadrotor: " << space.size() << " architectures, scenario "
                << options.scenario << ", " << options.steps << " env steps, " << comm.size()
                << " rank(s)\n";
    const auto wall_start = std::chrono::steady_clock::now();
    env::bullet::QuadrotorConfig train_quad = quad;
    train_quad.episode_seconds = train_episode_seconds;
    env::VecEnv<Quad> envs(config.num_envs, core::rank_seed(config.seed, comm.rank()),
                           config.env_threads, train_quad);
    rl::HyperPpo<Quad> trainer(config, space, envs, core::Rng{config.seed});
    if (comm.size() > 1) trainer.distribute(comm);
    if (!options.resume.empty()) {
      trainer.load_checkpoint(options.resume);
      if (root) std::cerr << "resumed at iteration " << trainer.iteration() << "\n";
    }

    // Learning curve: a fixed probe set spread over the space (by parameter count), one episode
    // each, evaluated every probe_every iterations.
    env::VecEnv<Quad> eval_envs(options.eval_envs, config.seed + 1000, config.env_threads, quad);
    const std::vector<std::size_t> probe =
        options.probe_archs > 0 ? nasrl_examples::spread_indices(space.size(), options.probe_archs)
                                : std::vector<std::size_t>{};
    std::ofstream curve;
    if (root) {
      curve.open(out / "curve.csv");
      curve << nasrl_examples::probe_curve_header;
    }
    auto probe_eval = [&](long env_steps) {
      eval::EvalOptions eval_options;
      eval_options.episodes = 1;
      eval_options.seed = config.seed + 77;
      const auto table = eval::evaluate_all(
          comm, [&](std::size_t i) { return trainer.ghn().estimate(space.at(probe[i])); },
          probe.size(), eval_envs, trainer.obs_norm(), eval_options);
      if (root) nasrl_examples::write_probe_row(curve, env_steps, table);
    };
    if (!probe.empty()) probe_eval(trainer.env_steps());
    trainer.train(options.steps, [&](const rl::IterationStats& stats) {
      if (!probe.empty() && stats.iteration % options.probe_every == 0) probe_eval(stats.env_steps);
    });
    const double train_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

    if (root)
      std::cerr << "evaluating all " << space.size() << " architectures, " << options.eval_episodes
                << " episodes each...\n";
    eval::EvalOptions eval_options;
    eval_options.episodes = options.eval_episodes;
    eval_options.seed = config.seed + 2000;
    if (root)
      eval_options.progress = [](std::size_t done, std::size_t count) {
        std::fprintf(stderr, "\r  %zu / %zu", done, count);
      };
    const auto eval_start = std::chrono::steady_clock::now();
    eval::ResultTable table = eval::evaluate_all(
        comm, [&](std::size_t i) { return trainer.ghn().estimate(space.at(i)); }, space.size(),
        eval_envs, trainer.obs_norm(), eval_options, quad_metrics);
    const double eval_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - eval_start).count();
    if (!root) return 0;  // rank 0 alone confirms, exports and writes the results
    std::fprintf(stderr, "\n");
    eval::write_csv(table, out / "architectures.csv");
    eval::write_csv(eval::survival_curve(table, 200), out / "survival.csv");
    eval::write_csv(eval::pareto_front(table), out / "pareto.csv");
    const std::vector<int> percents{90, 80, 70, 60, 50};
    const auto picks = eval::select_thresholds(table, percents);
    const auto raw_picks = eval::select_thresholds(table, percents, eval::Normalisation::raw_ratio);

    std::printf("\n%-8s %-18s %8s %12s %12s %10s\n", "pick", "architecture", "params",
                "mean return", "dist 5s [m]", "crash %");
    auto print_row = [](const std::string& name, const eval::ArchitectureResult& row) {
      std::printf("%-8s %-18s %8ld %12.2f %12.3f %10.1f\n", name.c_str(), row.arch.c_str(),
                  static_cast<long>(row.params), row.mean_return,
                  row.metrics.at("distance_last_5s"), 100.0 * row.metrics.at("crash"));
    };
    print_row("max", picks.max);
    for (int p : percents) print_row(std::to_string(p) + " %", picks.at(p));

    nlohmann::json results{{"scenario", options.scenario},
                           {"env_steps", trainer.env_steps()},
                           {"train_seconds", train_seconds},
                           {"eval_seconds", eval_seconds},
                           {"architectures", space.size()},
                           {"eval_episodes", options.eval_episodes},
                           {"seed", config.seed},
                           {"std_mode", std_mode},
                           {"ranks", comm.size()},
                           {"max", nasrl_examples::row_json(picks.max)}};
    for (int p : percents) {
      results["min_max"][std::to_string(p)] = nasrl_examples::row_json(picks.at(p));
      results["raw_ratio"][std::to_string(p)] = nasrl_examples::row_json(raw_picks.at(p));
    }

    // The picks were made on a few episodes each; confirm them on fresh start states.
    eval::EvalOptions confirm_options;
    confirm_options.episodes = options.confirm_episodes;
    confirm_options.seed = config.seed + 4000;
    std::printf("\nconfirmation on %d new episodes each:\n", options.confirm_episodes);
    for (const auto& [name, row] :
         {std::pair{std::string("max"), picks.max}, std::pair{std::string("90 %"), picks.at(90)},
          std::pair{std::string("80 %"), picks.at(80)}}) {
      const auto confirmed =
          eval::evaluate_policy(trainer.ghn().estimate(arch::Architecture::parse(row.arch)),
                                eval_envs, trainer.obs_norm(), confirm_options, quad_metrics);
      print_row(name, confirmed);
      results["confirmation"][name] = nasrl_examples::row_json(confirmed);
    }
    results["confirmation"]["episodes"] = options.confirm_episodes;

    const auto arch80 = arch::Architecture::parse(picks.at(80).arch);
    const auto policy80 = trainer.ghn().estimate(arch80);
    record_trajectory(policy80, trainer.obs_norm(), quad, config.seed + 3000,
                      out / "trajectory_80.csv");
    const auto report =
        deploy::export_c_header(policy80, trainer.obs_norm(), out / "policy_80.h", "quad_policy");
    results["export"] = {{"arch", picks.at(80).arch},
                         {"weight_bytes", report.weight_bytes},
                         {"stack_bytes", report.stack_bytes}};
    std::printf("\nexported %s (%s): %zu bytes of weights, %zu bytes of stack\n",
                (out / "policy_80.h").c_str(), picks.at(80).arch.c_str(), report.weight_bytes,
                report.stack_bytes);

    if (options.baseline) {
      rl::PpoConfig baseline_config = config;
      baseline_config.policy_hidden = options.baseline_hidden;
      baseline_config.csv_log = (out / "baseline_train.csv").string();
      baseline_config.checkpoint = (out / "baseline.ckpt").string();
      env::VecEnv<Quad> baseline_envs(config.num_envs, config.seed, config.env_threads, train_quad);
      rl::Ppo<Quad> ppo(baseline_config, baseline_envs, core::Rng{config.seed});
      const auto baseline_start = std::chrono::steady_clock::now();
      ppo.train(trainer.env_steps());
      const double baseline_seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - baseline_start).count();
      auto row = eval::evaluate_policy(ppo.policy(), eval_envs, ppo.obs_norm(), eval_options,
                                       quad_metrics);
      row.arch = "ppo " + row.arch;
      print_row("ppo", row);
      results["baseline"] = nasrl_examples::row_json(row);
      results["baseline"]["train_seconds"] = baseline_seconds;
    }
    write_text(out / "results.json", results.dump(2) + "\n");
    plot_all(out, !probe.empty());
    std::printf("results in %s\n", out.c_str());
  } catch (const std::exception& error) {
    if (comm.size() > 1) comm.abort(error.what());
    std::cerr << "hyperppo_quadrotor: " << error.what() << "\n";
    return 1;
  }
  return 0;
}

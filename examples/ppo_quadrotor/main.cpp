// ppo_quadrotor — regular PPO with one fixed MLP on the Bullet quadrotor: the baseline that
// HyperPPO is compared with.
//   ppo_quadrotor --policy-hidden 64 64 --steps 20000000 --scenario static_goal --out runs/ppo
// Outputs in --out: config.json, train.csv, learning_curve.png, results.json (deterministic
// evaluation: mean return, distance to the goal over the last 5 s, crash rate), checkpoint.ckpt,
// policy.ckpt (the policy and its normaliser, deploy::load_policy) and policy.h (its C export).
// --randomize trains on randomised airframes; --airframes K also judges the policy on K of them;
// --init-policy FILE starts from a saved policy (fine-tuning with other settings);
// --error-integral adds the integral of the position error to the observation (21 entries,
// env::bullet::QuadrotorWithErrorIntegral).
// Data-parallel under MPI, unchanged: `mpirun -np K ppo_quadrotor --env-threads 1 ...`
// (rank-specific environments, --steps counts all ranks, rank 0 writes the outputs).

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "nasrl/deploy/c_header.hpp"
#include "nasrl/deploy/policy_file.hpp"
#include "nasrl/env/bullet/quadrotor.hpp"
#include "nasrl/env/bullet/quadrotor_error_integral.hpp"
#include "nasrl/eval/evaluate.hpp"
#include "nasrl/eval/task_metrics.hpp"
#include "nasrl/rl/config_json.hpp"
#include "nasrl/rl/ppo.hpp"

#include "../common/communicator.hpp"
#include "../common/help_format.hpp"
#include "../common/output_files.hpp"
#include "../common/ppo_cli.hpp"
#include "../common/quad_robustness.hpp"
#include "../common/stop_on_signal.hpp"

namespace fs = std::filesystem;
using namespace nasrl;

namespace {

struct Job {
  rl::PpoConfig config;
  long steps = 0;
  std::string resume;
  std::string init_policy;  // a policy file whose weights and normaliser training starts from
  int eval_episodes = 0;
  bool randomize = false;
  env::bullet::QuadrotorConfig train_quad, eval_quad;
  nasrl_examples::AirframeJudging judging;
};

// Trains PPO on the quadrotor observed as E, then (rank 0) evaluates and writes the policy;
// returns results.json's content (empty on other ranks).
template <class E>
nlohmann::json train_and_judge(Job job, core::Communicator& comm, const fs::path& out) {
  rl::PpoConfig config = job.config;
  std::optional<deploy::PolicyFile> start;
  if (!job.init_policy.empty()) {
    start = deploy::load_policy(fs::path(job.init_policy));
    core::require(start->policy.input_size() == E::obs_dim, "--init-policy '", job.init_policy,
                  "' reads ", start->policy.input_size(), " observations, expected ", E::obs_dim,
                  E::obs_dim == 18 ? " (a policy trained without --error-integral)"
                                   : " (a policy trained with --error-integral)");
    const auto widths = start->policy.hidden_widths();
    config.policy_hidden.assign(widths.begin(), widths.end());
  }
  env::VecEnv<E> envs(config.num_envs, core::rank_seed(config.seed, comm.rank()),
                      config.env_threads, job.train_quad);
  rl::Ppo<E> ppo(config, envs, core::Rng{config.seed});
  if (comm.size() > 1) ppo.distribute(comm);
  if (start) {
    core::RunningNorm<E::obs_dim> obs_norm(E::obs_dim, start->obs_norm.clip(),
                                           start->obs_norm.epsilon());
    obs_norm.merge(start->obs_norm.mean(), start->obs_norm.m2(), start->obs_norm.count());
    ppo.set_obs_norm(obs_norm);
    ppo.policy() = std::move(start->policy);
  }
  if (!job.resume.empty()) ppo.load_checkpoint(job.resume);
  {
    const nasrl_examples::StopOnSignal stop(comm.size() == 1);
    ppo.train(job.steps, [&](const rl::IterationStats&) { stop.poll(ppo); });
    stop.finish(ppo, "ppo_quadrotor");
  }
  if (!comm.is_root()) return {};  // rank 0 alone evaluates and writes the results

  env::VecEnv<E> eval_envs(job.eval_episodes, config.seed + 1000, config.env_threads,
                           job.eval_quad);
  eval::EvalOptions options;
  options.episodes = job.eval_episodes;
  options.seed = config.seed + 2000;
  const auto row =
      eval::evaluate_policy(ppo.policy(), eval_envs, ppo.obs_norm(), options,
                            nasrl::eval::hover_metrics_of<nasrl::env::bullet::Quadrotor>);
  nlohmann::json results{{"arch", row.arch},
                         {"params", row.params},
                         {"env_steps", ppo.env_steps()},
                         {"mean_return", row.mean_return},
                         {"std_return", row.std_return},
                         {"distance_last_5s", row.metrics.at("distance_last_5s")},
                         {"crash_rate", row.metrics.at("crash")},
                         {"randomize", job.randomize},
                         {"init_policy", job.init_policy},
                         {"observation_size", E::obs_dim}};
  if (job.judging.airframes > 0) {
    job.judging.seed = config.seed + 8000;
    job.judging.threads = config.env_threads;
    results["airframes"] = nasrl_examples::judge_on_airframes<E>(
        ppo.policy(), ppo.obs_norm(), job.eval_quad, job.judging, row.arch);
  }
  deploy::save_policy(out / "policy.ckpt", ppo.policy(), ppo.obs_norm());
  deploy::export_c_header(ppo.policy(), ppo.obs_norm(), out / "policy.h", "quad_policy");
  return results;
}

}  // namespace

int main(int argc, char** argv) {
  nasrl_examples::JobCommunicator job(argc, argv);
  core::Communicator& comm = job.get();
  const bool root = comm.is_root();
  rl::PpoConfig config;
  long steps = 10'000'000;
  std::string scenario = "static_goal", out_dir = "out/ppo_quadrotor", resume, config_json;
  int eval_episodes = 20;
  // Training episodes end (truncated, bootstrapped) after this many seconds; evaluation keeps the
  // 15 s episode. With 15 s episodes the early crash leaves >90 % of the samples on the floor and
  // only ~5 episode starts per iteration, and PPO did not learn to hover in 6 M steps; with 2 s
  // it hovers after ~2 M.
  double train_episode_seconds = 2.0;
  bool randomize = false, error_integral = false;
  int max_action_latency = env::bullet::QuadrotorRandomization{}.max_action_latency;
  nasrl_examples::AirframeJudging judging;
  CLI::App app{"Regular PPO with a fixed MLP policy on the Bullet quadrotor."};
  nasrl_examples::use_help_format(app);
  app.add_option("--config", config_json, "PpoConfig JSON (flags override it)")->group("Run");
  app.add_option("--steps", steps, "environment steps")->capture_default_str()->group("Run");
  app.add_option("--scenario", scenario, "static_goal, dynamic_goal, lissajous, bezier or mix")
      ->capture_default_str()
      ->group("Quadrotor");
  app.add_option("--out", out_dir, "output folder")->capture_default_str()->group("Run");
  app.add_option("--resume", resume, "continue from this checkpoint")->group("Run");
  std::string init_policy;
  app.add_option("--init-policy", init_policy,
                 "start from this policy file's weights and observation normaliser (its hidden "
                 "widths replace --policy-hidden), e.g. to fine-tune a policy on randomised "
                 "airframes")
      ->excludes("--resume")
      ->group("Run");
  app.add_option("--eval-episodes", eval_episodes, "evaluation episodes")
      ->capture_default_str()
      ->group("Evaluation");
  app.add_option("--train-episode-seconds", train_episode_seconds,
                 "length of training episodes (evaluation episodes stay 15 s)")
      ->capture_default_str()
      ->group("Quadrotor");
  app.add_flag("--randomize", randomize,
               "train on a new randomised airframe per episode (mass, inertia, thrust, motors, "
               "gyro bias, action latency) with QuadSwarm's sensor noise")
      ->group("Robustness");
  app.add_option("--max-action-latency", max_action_latency,
                 "--randomize: action latency drawn from 0..this many control steps (judging "
                 "keeps the default range)")
      ->capture_default_str()
      ->check(CLI::Range(0, env::bullet::max_action_latency))
      ->group("Robustness");
  app.add_flag("--error-integral", error_integral,
               "the policy also observes the clipped integral of the position error (21 entries)")
      ->group("Quadrotor");
  nasrl_examples::add_airframe_options(app, judging);
  if (!nasrl_examples::load_config_flag(argc, argv, config, config_json, comm, "ppo_quadrotor"))
    return 1;
  nasrl_examples::add_ppo_config_options(app, config);
  CLI11_PARSE(app, argc, argv);

  try {
    const fs::path out = out_dir;
    if (root) fs::create_directories(out);
    nasrl_examples::default_outputs_to(app, out, config);
    if (root) rl::save_config(config, out / "config.json");
    env::bullet::QuadrotorConfig quad;
    if (scenario != "mix") {
      bool found = false;
      for (auto s : env::bullet::all_scenarios)
        if (scenario == env::bullet::scenario_name(s)) {
          quad = env::bullet::QuadrotorConfig::only(s);
          found = true;
        }
      core::require(found, "--scenario '", scenario, "' is unknown");
    }
    Job run{config, steps, resume, init_policy, eval_episodes, randomize, {}, quad, judging};
    run.train_quad = randomize ? nasrl_examples::randomized(quad) : quad;
    run.train_quad.randomize.max_action_latency = max_action_latency;
    run.train_quad.episode_seconds = train_episode_seconds;
    const nlohmann::json results =
        error_integral ? train_and_judge<env::bullet::QuadrotorWithErrorIntegral>(run, comm, out)
                       : train_and_judge<env::bullet::Quadrotor>(run, comm, out);
    if (!root) return 0;
    nasrl_examples::write_text(out / "results.json", results.dump(2) + "\n");
    std::cout << results.dump(2) << "\n";
    const std::string script = (out / "curve.gp").string();
    std::ofstream(script) << "set terminal pngcairo size 700,450\nset output '"
                          << (out / "learning_curve.png").string()
                          << "'\nset datafile separator ','\nset xlabel 'env steps'\nset ylabel "
                             "'mean episode return'\nplot '"
                          << config.csv_log << "' every ::1 using 2:4 with lines notitle\n";
    nasrl_examples::run_gnuplot(script);
  } catch (const nasrl_examples::StoppedBySignal& stopped) {
    std::cout << stopped.message << std::endl;
    return 0;
  } catch (const std::exception& error) {
    if (comm.size() > 1) comm.abort(error.what());
    std::cerr << "ppo_quadrotor: " << error.what() << "\n";
    return 1;
  }
  return 0;
}

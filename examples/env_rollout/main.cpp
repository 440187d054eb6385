// env_rollout: runs one environment with a scripted or random policy and writes its trajectory.
//   env_rollout --env quadrotor --scenario bezier --steps 1500 --out rollout
// Outputs in --out: trajectory.csv (one row per control step), results.json (return, steps,
// crash and tracking summary), and for the quadrotor trajectory.png, the 3D path against the
// goal (drawn with gnuplot when it is installed; skipped with a note otherwise).
// Scripted policies: the quadrotor's HoverController (position tracking from the observation)
// and an energy-pumping swing-up with a PD catch for the pendulum.

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "../common/help_format.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/env/bullet/quadrotor.hpp"
#include "nasrl/env/bullet/quadrotor_controller.hpp"
#include "nasrl/env/pendulum.hpp"

namespace fs = std::filesystem;
using namespace nasrl;
using env::Pendulum;

namespace {

struct Options {
  std::string env = "quadrotor";
  std::string policy = "scripted";
  std::string scenario = "mix";
  std::string preset = "quadswarm";
  int steps = 1500;
  std::uint64_t seed = 1;
  bool thrust_noise = true;
  std::string out = "env_rollout_out";
};

// Pendulum-v1 dynamics: theta'' = 15 sin(theta) + 3 u. H = theta'^2 / 2 + 15 cos(theta) is 15 at
// rest upright and changes at rate 3 u theta', so pushing along theta' raises it.
Pendulum::Action pendulum_policy(const Pendulum::Observation& obs) {
  const double theta = std::atan2(obs[1], obs[0]);
  const double theta_dot = obs[2];
  double torque;
  if (obs[0] > 0.85) {
    torque = -(12.0 * theta + 2.5 * theta_dot);
  } else {
    const double energy = 0.5 * theta_dot * theta_dot + 15.0 * obs[0];
    torque = (energy < 15.0 ? 2.0 : -2.0) * (theta_dot >= 0 ? 1.0 : -1.0);
  }
  return Pendulum::Action::Constant(std::clamp(torque / Pendulum::max_torque, -1.0, 1.0));
}

nlohmann::json run_pendulum(const Options& options, std::ofstream& csv) {
  Pendulum pendulum;
  core::Rng rng(options.seed + 1);
  auto obs = pendulum.reset(options.seed);
  csv << "step,theta,theta_dot,action,reward\n";
  double total = 0.0;
  int episodes = 0;
  for (int t = 0; t < options.steps; ++t) {
    const Pendulum::Action action = options.policy == "random"
                                        ? Pendulum::Action::Constant(rng.uniform(-1.0, 1.0))
                                        : pendulum_policy(obs);
    const auto step = pendulum.step(action);
    total += step.reward;
    csv << t << ',' << pendulum.theta() << ',' << pendulum.theta_dot() << ',' << action[0] << ','
        << step.reward << '\n';
    obs = step.observation;
    if (step.truncated || step.terminated) {
      ++episodes;
      obs = pendulum.reset(options.seed + static_cast<std::uint64_t>(episodes));
    }
  }
  return {{"return", total}, {"steps", options.steps}, {"episodes_finished", episodes}};
}

nlohmann::json run_quadrotor(const Options& options, std::ofstream& csv) {
  using env::bullet::Quadrotor;
  env::bullet::QuadrotorConfig config;
  if (options.scenario != "mix")
    config = env::bullet::QuadrotorConfig::only(env::bullet::parse_scenario(options.scenario));
  if (options.preset == "cf2x") config.dynamics = env::bullet::crazyflie_cf2x();
  config.thrust_noise = options.thrust_noise;
  Quadrotor quad(config);
  const env::bullet::HoverController controller(config.dynamics);
  core::Rng rng(options.seed + 1);
  auto obs = quad.reset(options.seed);
  std::cerr << "quadrotor: scenario " << env::bullet::scenario_name(quad.scenario()) << ", "
            << options.steps << " steps of " << Quadrotor::control_dt << " s\n";
  csv << "step,time,x,y,z,goal_x,goal_y,goal_z,vx,vy,vz,r22,wx,wy,wz,a0,a1,a2,a3,reward,"
         "distance,on_floor,crashed\n";
  double total = 0.0, distance_sum = 0.0;
  int episodes = 0, crashed_episodes = 0;
  bool crashed = false;
  for (int t = 0; t < options.steps; ++t) {
    Quadrotor::Action action;
    if (options.policy == "random")
      for (int k = 0; k < 4; ++k) action[k] = rng.uniform(-1.0, 1.0);
    else
      action = controller.action(obs);
    const auto step = quad.step(action);
    total += step.reward;
    distance_sum += step.info.distance_to_goal;
    crashed = step.info.crashed;
    const Eigen::Vector3d p = quad.position(), g = quad.goal(), v = quad.velocity(),
                          w = quad.body_angular_velocity();
    csv << t << ',' << quad.time() << ',' << p.x() << ',' << p.y() << ',' << p.z() << ',' << g.x()
        << ',' << g.y() << ',' << g.z() << ',' << v.x() << ',' << v.y() << ',' << v.z() << ','
        << quad.rotation()(2, 2) << ',' << w.x() << ',' << w.y() << ',' << w.z() << ',' << action[0]
        << ',' << action[1] << ',' << action[2] << ',' << action[3] << ',' << step.reward << ','
        << step.info.distance_to_goal << ',' << int{step.info.on_floor} << ','
        << int{step.info.crashed} << '\n';
    obs = step.observation;
    if (step.truncated || step.terminated) {
      ++episodes;
      crashed_episodes += step.info.crashed ? 1 : 0;
      obs = quad.reset(options.seed + static_cast<std::uint64_t>(episodes));
      crashed = false;
    }
    if ((t + 1) % 500 == 0)
      std::cerr << "step " << t + 1 << "/" << options.steps << ", distance to goal "
                << step.info.distance_to_goal << " m\n";
  }
  return {{"return", total},
          {"steps", options.steps},
          {"episodes_finished", episodes},
          {"crashed_episodes", crashed_episodes},
          {"crashed_in_current_episode", crashed},
          {"mean_distance_to_goal", distance_sum / options.steps}};
}

// A 3D plot of position against goal; false (with a note) when gnuplot is missing or fails.
bool plot_quadrotor(const fs::path& out) {
  if (std::system("command -v gnuplot > /dev/null 2>&1") != 0) {
    std::cerr << "gnuplot not found: skipping trajectory.png\n";
    return false;
  }
  const fs::path script = out / "trajectory.gp";
  {
    std::ofstream gp(script);
    gp << "set terminal pngcairo size 900,700\n"
       << "set output '" << (out / "trajectory.png").string() << "'\n"
       << "set datafile separator ','\n"
       << "set key autotitle columnhead\n"
       << "set xlabel 'x [m]'\nset ylabel 'y [m]'\nset zlabel 'z [m]'\n"
       << "set title 'quadrotor position vs goal'\nset ticslevel 0\n"
       << "splot '" << (out / "trajectory.csv").string()
       << "' using 3:4:5 with lines lw 2 title 'position', '' using 6:7:8 with lines lw 1 dt 2 "
          "title 'goal'\n";
  }
  const std::string command = "gnuplot '" + script.string() + "'";
  if (std::system(command.c_str()) != 0) {
    std::cerr << "gnuplot failed: no trajectory.png\n";
    return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  CLI::App app{"Roll out one nasrl environment with a scripted or random policy"};
  nasrl_examples::use_help_format(app);
  app.add_option("--env", options.env, "environment")
      ->check(CLI::IsMember({"pendulum", "quadrotor"}))
      ->group("Run");
  app.add_option("--policy", options.policy, "policy")
      ->check(CLI::IsMember({"scripted", "random"}))
      ->group("Run");
  app.add_option("--scenario", options.scenario, "quadrotor scenario")
      ->check(CLI::IsMember({"mix", "static_goal", "dynamic_goal", "lissajous", "bezier"}))
      ->group("Quadrotor");
  app.add_option("--preset", options.preset, "quadrotor dynamics")
      ->check(CLI::IsMember({"quadswarm", "cf2x"}))
      ->group("Quadrotor");
  app.add_option("--steps", options.steps, "control steps")
      ->check(CLI::PositiveNumber)
      ->group("Run");
  app.add_option("--seed", options.seed, "episode seed")->group("Run");
  app.add_flag("!--no-thrust-noise", options.thrust_noise,
               "switch off the quadrotor's OU thrust noise")
      ->group("Quadrotor");
  app.add_option("--out", options.out, "output folder")->group("Run");
  app.option_defaults()->always_capture_default();
  CLI11_PARSE(app, argc, argv);

  try {
    const fs::path out(options.out);
    fs::create_directories(out);
    std::ofstream csv(out / "trajectory.csv");
    if (!csv) core::fail("env_rollout: cannot write ", (out / "trajectory.csv").string());
    nlohmann::json results =
        options.env == "pendulum" ? run_pendulum(options, csv) : run_quadrotor(options, csv);
    csv.close();
    results["env"] = options.env;
    results["policy"] = options.policy;
    results["seed"] = options.seed;
    if (options.env == "quadrotor") results["plot"] = plot_quadrotor(out) ? "trajectory.png" : "";
    std::ofstream(out / "results.json") << results.dump(2) << '\n';
    std::cerr << results.dump() << "\nwrote " << (out / "trajectory.csv").string() << '\n';
  } catch (const std::exception& e) {
    std::cerr << "env_rollout: " << e.what() << '\n';
    return 1;
  }
  return 0;
}

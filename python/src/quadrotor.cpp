// nasrl.envs.Quadrotor and the quadrotor trainers.
#include <nasrl/env/bullet/quadrotor.hpp>
#include <nasrl/eval/task_metrics.hpp>

#include "env_family.hpp"

namespace nasrl::python {

using env::bullet::Quadrotor;
using env::bullet::QuadrotorConfig;
using env::bullet::QuadrotorInfo;

template <>
struct EnvTraits<Quadrotor> {
  static constexpr const char* name = "Quadrotor";

  // Flat options over QuadrotorConfig; the nested airframe and randomisation ranges keep their
  // C++ defaults (docs/design.md §9).
  static QuadrotorConfig config_of(const py::dict& kwargs) {
    std::string scenario = "mix";
    std::string airframe = "crazyflie_quadswarm";
    std::string sensor_noise = "none";
    QuadrotorConfig config;
    auto& weights = config.scenario_weights;
    read_options(kwargs, name,
                 {{"scenario", &scenario},
                  {"scenario_weights", &weights},
                  {"airframe", &airframe},
                  {"thrust_noise", &config.thrust_noise},
                  {"episode_seconds", &config.episode_seconds},
                  {"end_episode_on_crash", &config.end_episode_on_crash},
                  {"sensor_noise", &sensor_noise},
                  {"spawn_box", &config.spawn_box},
                  {"min_spawn_height", &config.min_spawn_height},
                  {"randomize", &config.randomize.enabled},
                  {"max_action_latency", &config.randomize.max_action_latency}});
    if (scenario != "mix") {
      core::require(!kwargs.contains("scenario_weights"), name, ": scenario '", scenario,
                    "' and scenario_weights given, expected one of them");
      weights = QuadrotorConfig::only(env::bullet::parse_scenario(scenario)).scenario_weights;
    }
    if (airframe == "crazyflie_cf2x")
      config.dynamics = env::bullet::crazyflie_cf2x();
    else
      core::require(airframe == "crazyflie_quadswarm", name, ": airframe '", airframe,
                    "', expected 'crazyflie_quadswarm' or 'crazyflie_cf2x'");
    if (sensor_noise == "quadswarm")
      config.sensor_noise = env::bullet::QuadrotorSensorNoise::quadswarm();
    else
      core::require(sensor_noise == "none", name, ": sensor_noise '", sensor_noise,
                    "', expected 'none' or 'quadswarm'");
    env::bullet::validate(config, Quadrotor::control_dt, Quadrotor::highest_spawn);
    return config;
  }

  template <class F>
  static void visit_info(const QuadrotorInfo& info, F&& f) {
    f("distance_to_goal", info.distance_to_goal);
    f("mean_distance_to_goal", info.mean_distance_to_goal);
    f("on_floor", info.on_floor);
    f("crashed", info.crashed);
    f("physics_diverged", info.physics_diverged);
    f("scenario", static_cast<int>(info.scenario));  // index into nasrl.envs.SCENARIOS
  }

  // The main job's hover metrics (eval::hover_metrics).
  static std::map<std::string, double> metrics(const std::vector<QuadrotorInfo>& infos) {
    return eval::hover_metrics_of<Quadrotor>(infos);
  }
};

void bind_quadrotor(py::module_& m) {
  bind_env_family<Quadrotor>(m, "Quadrotor");
  std::vector<std::string> scenarios;
  for (auto scenario : env::bullet::all_scenarios)
    scenarios.emplace_back(env::bullet::scenario_name(scenario));
  m.attr("SCENARIOS") = scenarios;
}

}  // namespace nasrl::python

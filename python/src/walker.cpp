// nasrl.envs.Walker and the walker trainers.
#include <nasrl/env/bullet/walker.hpp>
#include <nasrl/eval/task_metrics.hpp>

#include "env_family.hpp"

namespace nasrl::python {

using env::bullet::Walker;
using env::bullet::WalkerConfig;
using env::bullet::WalkerInfo;

template <>
struct EnvTraits<Walker> {
  static constexpr const char* name = "Walker";

  static WalkerConfig config_of(const py::dict& kwargs) {
    WalkerConfig config;
    read_options(kwargs, name,
                 {{"physics_substeps", &config.physics_substeps},
                  {"solver_iterations", &config.solver_iterations},
                  {"gravity", &config.gravity},
                  {"ground_friction", &config.ground_friction},
                  {"leg_friction", &config.leg_friction},
                  {"hull_friction", &config.hull_friction},
                  {"terrain_roughness", &config.terrain_roughness},
                  {"initial_push", &config.initial_push},
                  {"max_episode_steps", &config.max_episode_steps}});
    return config;
  }

  template <class F>
  static void visit_info(const WalkerInfo& info, F&& f) {
    f("fell", info.fell);
    f("physics_diverged", info.physics_diverged);
    f("x_distance", info.x_distance);
    f("joint_torques", info.joint_torques);
  }

  // Per evaluation episode: fell or not, and how far the hull got (m).
  static std::map<std::string, double> metrics(const std::vector<WalkerInfo>& infos) {
    return eval::walker_metrics(infos);
  }
};

void bind_walker(py::module_& m) {
  bind_env_family<Walker>(m, "Walker");
}

}  // namespace nasrl::python

// nasrl.envs.Pendulum and the Pendulum trainers.
#include <nasrl/env/pendulum.hpp>

#include "env_family.hpp"

namespace nasrl::python {

template <>
struct EnvTraits<env::Pendulum> {
  static constexpr const char* name = "Pendulum";
  static env::PendulumConfig config_of(const py::dict& kwargs) {
    env::PendulumConfig config;
    read_options(kwargs, name, {{"max_episode_steps", &config.max_episode_steps}});
    return config;
  }
  template <class F>
  static void visit_info(const env::PendulumInfo&, F&&) {}
};

void bind_pendulum(py::module_& m) {
  bind_env_family<env::Pendulum>(m, "Pendulum");
}

}  // namespace nasrl::python

#pragma once
// QuadrotorWithErrorIntegral: the quadrotor whose observation also holds the clipped integral of
// its position error, as a PID controller's I term:
//   [Quadrotor's 18 entries, I_x, I_y, I_z],
//   I <- clip(I + control_dt * clip(pos - goal, +-error_clip), +-integral_clip)  per axis,
// updated after every step from the observed position error (entries 0-2, sensor noise included,
// what a firmware's state estimate gives), zero after a reset. A memoryless policy holds a
// heavier, weaker or lopsided airframe off the goal by the error it needs to command the extra
// thrust; with the integral beside the state it can null that error.
// Both clips bound what a 2 s training episode can show the policy (1 s of the largest error),
// so that a 15 s evaluation episode does not wind the integral up beyond it.

#include <string>
#include <utility>

#include <Eigen/Core>

#include "nasrl/core/checkpoint.hpp"
#include "nasrl/core/error.hpp"
#include "nasrl/env/bullet/quadrotor.hpp"
#include "nasrl/env/env.hpp"

namespace nasrl::env::bullet {

class QuadrotorWithErrorIntegral {
 public:
  static constexpr int obs_dim = Quadrotor::obs_dim + 3;
  static constexpr int act_dim = Quadrotor::act_dim;
  using Observation = Vector<double, obs_dim>;
  using Action = Quadrotor::Action;
  using Info = Quadrotor::Info;
  using Config = Quadrotor::Config;

  static constexpr double control_dt = Quadrotor::control_dt;
  static constexpr double error_clip = 0.25;     // m
  static constexpr double integral_clip = 0.25;  // m s

  explicit QuadrotorWithErrorIntegral(Config config = {}) : quad_(std::move(config)) {}

  Observation reset(std::uint64_t seed) {
    integral_.setZero();
    return observe(quad_.reset(seed));
  }

  Step<obs_dim, Info> step(const Action& action) {
    auto inner = quad_.step(action);  // checks the action first: a refused one changes nothing
    integral_ = integrated(integral_, inner.observation.head<3>());
    Step<obs_dim, Info> result;
    result.observation = observe(inner.observation);
    result.reward = inner.reward;
    result.terminated = inner.terminated;
    result.truncated = inner.truncated;
    result.info = std::move(inner.info);
    return result;
  }

  // One update of the integral from the observed position error, as step() does it (and as a
  // firmware controller running an exported policy must).
  [[nodiscard]] static Eigen::Vector3d integrated(const Eigen::Vector3d& integral,
                                                  const Eigen::Vector3d& error) {
    return (integral + control_dt * error.cwiseMax(-error_clip).cwiseMin(error_clip))
        .cwiseMax(-integral_clip)
        .cwiseMin(integral_clip);
  }

  [[nodiscard]] int max_episode_steps() const { return quad_.max_episode_steps(); }
  [[nodiscard]] const Eigen::Vector3d& error_integral() const { return integral_; }
  [[nodiscard]] Eigen::Vector3d position() const { return quad_.position(); }
  [[nodiscard]] const Eigen::Vector3d& goal() const { return quad_.goal(); }
  [[nodiscard]] const Quadrotor& quadrotor() const { return quad_; }

  void save_state(core::CheckpointWriter& writer, const std::string& prefix) const {
    quad_.save_state(writer, prefix + "/quadrotor");
    writer.add_matrix(prefix + "/error_integral", integral_);
  }
  // Reads and checks the integral before the quadrotor, so that a bad record leaves both as
  // they were.
  void load_state(const core::CheckpointReader& reader, const std::string& prefix) {
    Eigen::Vector3d integral;
    reader.read_matrix(prefix + "/error_integral", integral);
    for (Index i = 0; i < 3; ++i)
      core::require(integral[i] >= -integral_clip && integral[i] <= integral_clip,
                    "QuadrotorWithErrorIntegral::load_state: '", prefix, "/error_integral'[", i,
                    "] = ", integral[i], ", expected a value in [", -integral_clip, ", ",
                    integral_clip, "]");
    quad_.load_state(reader, prefix + "/quadrotor");
    integral_ = integral;
  }

 private:
  Observation observe(const Quadrotor::Observation& state) const {
    Observation observation;
    observation.head<Quadrotor::obs_dim>() = state;
    observation.tail<3>() = integral_;
    return observation;
  }

  Quadrotor quad_;
  Eigen::Vector3d integral_ = Eigen::Vector3d::Zero();
};

}  // namespace nasrl::env::bullet

#pragma once
// The quadrotor with the clipped integral of its position error, as a PID controller's I term,
// updated after every step from the observed position error (entries 0-2, sensor noise included,
// what a firmware's state estimate gives), zero after a reset:
//   I <- clip(I + control_dt * clip(pos - goal, +-error_clip), +-integral_clip)  per axis.
// A memoryless policy holds a heavier, weaker or lopsided airframe off the goal by the error it
// needs to command the extra thrust or tilt; the integral lets the error go to zero. Two uses:
//
// QuadrotorWithErrorIntegral (21 entries): [Quadrotor's 18 entries, I_x, I_y, I_z]; the policy
//   learns what to do with I. Both clips bound what a 2 s training episode can show the policy
//   (1 s of the largest error), so that a 15 s evaluation episode does not wind I up beyond it.
// QuadrotorWithGoalShift (18 entries, the quadrotor's own layout): entries 0-2 are
//   pos - goal + goal_shift_gain * I, i.e. the goal the policy sees moves against a lasting error,
//   so that any position policy, one trained on the plain quadrotor included, integrates: its
//   steady state is the shifted error it needed, with the true error at zero. integral_clip
//   bounds the shift to 0.5 m per axis; the gain (0.5 / s) keeps the integral's time constant
//   (~2 s) slow against the policy's position loop.

#include <string>
#include <utility>

#include <Eigen/Core>

#include "nasrl/core/checkpoint.hpp"
#include "nasrl/core/error.hpp"
#include "nasrl/env/bullet/quadrotor.hpp"
#include "nasrl/env/env.hpp"

namespace nasrl::env::bullet {

// Where the integral goes: beside the state, or into the goal the policy sees.
enum class ErrorIntegralUse { observed, shifts_goal };

template <ErrorIntegralUse use>
class QuadrotorErrorIntegralOf {
 public:
  static constexpr bool observed = use == ErrorIntegralUse::observed;
  static constexpr int obs_dim = observed ? Quadrotor::obs_dim + 3 : Quadrotor::obs_dim;
  static constexpr int act_dim = Quadrotor::act_dim;
  using Observation = Vector<double, obs_dim>;
  using Action = Quadrotor::Action;
  using Info = Quadrotor::Info;
  using Config = Quadrotor::Config;

  static constexpr double control_dt = Quadrotor::control_dt;
  static constexpr double error_clip = 0.25;                      // m
  static constexpr double integral_clip = observed ? 0.25 : 1.0;  // m s
  static constexpr double goal_shift_gain = 0.5;                  // 1/s (shifts_goal)

  explicit QuadrotorErrorIntegralOf(Config config = {}) : quad_(std::move(config)) {}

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
                    "QuadrotorErrorIntegralOf::load_state: '", prefix, "/error_integral'[", i,
                    "] = ", integral[i], ", expected a value in [", -integral_clip, ", ",
                    integral_clip, "]");
    quad_.load_state(reader, prefix + "/quadrotor");
    integral_ = integral;
  }

 private:
  Observation observe(const Quadrotor::Observation& state) const {
    Observation observation;
    observation.template head<Quadrotor::obs_dim>() = state;
    if constexpr (observed)
      observation.template tail<3>() = integral_;
    else
      observation.template head<3>() += goal_shift_gain * integral_;
    return observation;
  }

  Quadrotor quad_;
  Eigen::Vector3d integral_ = Eigen::Vector3d::Zero();
};

using QuadrotorWithErrorIntegral = QuadrotorErrorIntegralOf<ErrorIntegralUse::observed>;
using QuadrotorWithGoalShift = QuadrotorErrorIntegralOf<ErrorIntegralUse::shifts_goal>;

}  // namespace nasrl::env::bullet

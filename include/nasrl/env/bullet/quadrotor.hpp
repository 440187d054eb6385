#pragma once
// bullet::Quadrotor: a Crazyflie-class quadrotor as one Bullet btRigidBody above a static floor
// plane, modelled after QuadSwarm (the simulator HyperPPO trained on, seed 000 §IV-D) and
// docs/design.md §9.
//
// Airframe (motor layout, presets, randomisation): quadrotor_airframe.hpp.
//
// Observation (18 doubles, no normalisation; the trainer's RunningNorm and the exported C header
// normalise). World frame: z up, origin on the floor at the room's centre. Body frame as above.
//   index  entry                                   frame       unit
//   0-2    position - goal (x, y, z)               world       m
//   3-5    linear velocity (x, y, z)               world       m/s
//   6-14   rotation R (body -> world), row-major:  -           -
//          R00 R01 R02 R10 R11 R12 R20 R21 R22     (column k = body axis k in world coordinates)
//   15-17  angular velocity (roll, pitch, yaw rate) body       rad/s
// Sensor noise (Config::sensor_noise) is added to 0-5 and 15-17, the gyro bias to 15-17.
// Action: 4 motor commands in [-1, 1], in the airframe's motor order.
//
// Per control step (100 Hz): action a in [-1, 1]^4, delayed by the airframe's action_latency
// control steps (the motors idle until the first action arrives) -> command c = (a + 1) / 2.
// Then two 200 Hz
// physics substeps, each: motor lag as QuadSwarm (first-order filter on sqrt(c) with coefficient
// min(1, 4 dt / tau), tau = 0.15 s being the time the step response takes to settle), OU thrust
// noise (drawn once per control step, added as c * noise), thrust_i = thrust_max * scale_i *
// clamp(..),
// forces applied at the motor positions with btRigidBody::applyForce (world frame), the yaw
// torque with applyTorque, one btDiscreteDynamicsWorld step of exactly 5 ms.
//
// Reward (QuadSwarm's compute_reward_weighted, once per control step, dt = 0.005 the physics
// step as QuadSwarm uses): -dt * (|goal - pos| + 0.05 |a| + 1.0 on_floor + orient + 0.1 |omega|),
// orient = 1 on the floor and -R22 otherwise (QuadSwarm's choice), |a| of the clipped action.
//
// Floor: a real Bullet contact (box vs static plane at z = 0, friction 0.6). The plane reports a
// bounding box of the room's floor instead of an infinite one, so the broadphase skips the
// narrowphase while the drone is in the air; Bullet's multipoint plane contact gives the full
// contact patch at once, and CCD stops fast crashes at the surface. Touching it sets on_floor for
// that step and latches `crashed` for the episode; like QuadSwarm the episode goes on (the drone
// may take off again) unless Config::end_episode_on_crash. Walls and ceiling of the 10 x 10 x 10
// room (x, y in [-5, 5], z in [0, 10]) clamp the position and cancel the outward velocity, as
// QuadSwarm clips the position. A non-finite physics state ends the episode (terminated,
// physics_diverged, zero observation and reward); the next reset rebuilds the Bullet world.
//
// Randomisation (Config::randomize, off by default): reset(seed) draws the episode's airframe from
// a stream of its own, split from the seed, so the nominal episode of a seed stays the same.
//
// Snapshots (env::SnapshotEnv, replay_snapshot.hpp): an episode is a function of its config, seed
// and actions, so load_state replays them, which restores the floor contact's manifold and
// warm-start impulses with the body, motor, noise, goal and Rng states bitwise. Episodes changed
// by set_state, set_goal or set_motor_thrusts cannot be replayed and are refused by save_state.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include <btBulletDynamicsCommon.h>
#include <Eigen/Core>
#include <Eigen/LU>

#include "nasrl/core/checkpoint.hpp"
#include "nasrl/core/error.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/core/types.hpp"
#include "nasrl/env/bullet/quadrotor_config.hpp"
#include "nasrl/env/bullet/quadrotor_physics.hpp"
#include "nasrl/env/bullet/replay_snapshot.hpp"
#include "nasrl/env/env.hpp"

namespace nasrl::env::bullet {

class Quadrotor {
 public:
  static constexpr int obs_dim = 18;  // pos - goal, world velocity, R row-major, body omega
  static constexpr int act_dim = 4;
  using Observation = Vector<double, obs_dim>;
  using Action = Vector<double, act_dim>;
  using Info = QuadrotorInfo;
  using Config = QuadrotorConfig;

  static constexpr double physics_dt = QuadrotorRoom::physics_dt;  // 200 Hz
  static constexpr int substeps = 2;                               // 100 Hz control
  static constexpr double control_dt = physics_dt * substeps;
  static constexpr double room_half_width = QuadrotorRoom::half_width;
  static constexpr double room_height = QuadrotorRoom::height;
  static constexpr double highest_spawn = room_height - 0.5;
  static constexpr double ou_theta = 0.15;  // QuadSwarm's OUNoise defaults
  static constexpr double ou_sigma_per_ratio = 0.2;
  static constexpr double contact_tolerance = 1e-3;  // m, a contact point this close counts

  explicit Quadrotor(Config config = {})
      : config_(std::move(config)), max_steps_(checked_max_steps(config_)), log_(max_steps_) {
    airframe_ = {config_.dynamics, config_.sensor_noise};
    motor_alpha_ = motor_alpha(airframe_.dynamics);
    physics_ = std::make_unique<detail::QuadrotorPhysics>(config_.dynamics);
    reset(0);
  }

  Quadrotor(const Quadrotor&) = delete;  // Bullet objects point at each other
  Quadrotor& operator=(const Quadrotor&) = delete;

  Observation reset(std::uint64_t seed) {
    rng_.reseed(seed);
    if (diverged_) physics_ = std::make_unique<detail::QuadrotorPhysics>(config_.dynamics);
    diverged_ = false;
    if (config_.randomize.enabled) draw_airframe(seed);
    crashed_ = false;
    on_floor_ = false;
    steps_ = 0;
    distance_sum_ = 0.0;
    motor_sqrt_.setZero();  // QuadSwarm starts every episode with the motors stopped
    thrust_noise_.setZero();
    pending_actions_.fill(Action::Constant(-1.0));
    trajectory_.reset(sample_scenario(config_, rng_), config_.goal_region, rng_);
    const Eigen::Vector3d& goal = trajectory_.goal();
    Eigen::Vector3d position;
    for (int k = 0; k < 3; ++k)
      position[k] = goal[k] + rng_.uniform(-config_.spawn_box, config_.spawn_box);
    position.head<2>() =
        position.head<2>().cwiseMax(-room_half_width + 0.5).cwiseMin(room_half_width - 0.5);
    position.z() = std::clamp(position.z(), config_.min_spawn_height, highest_spawn);
    const double yaw = rng_.uniform(-std::numbers::pi, std::numbers::pi);
    Eigen::Matrix3d rotation;
    rotation << std::cos(yaw), -std::sin(yaw), 0, std::sin(yaw), std::cos(yaw), 0, 0, 0, 1;
    set_state(position, Eigen::Vector3d::Zero(), rotation, Eigen::Vector3d::Zero());
    log_.start(seed);
    return observation();
  }

  Step<obs_dim, Info> step(const Action& action) {
    core::require(!diverged_,
                  "Quadrotor::step: the physics diverged in the last step, expected a "
                  "reset(seed) before stepping again");
    const Action a = checked_clipped_action(action, "Quadrotor");
    log_.record(a);
    const QuadrotorDynamics& d = airframe_.dynamics;
    const int slots = d.action_latency + 1;
    pending_actions_[static_cast<std::size_t>(steps_ % slots)] = a;
    const Action& delayed = pending_actions_[static_cast<std::size_t>((steps_ + 1) % slots)];
    const Action command = 0.5 * (delayed.array() + 1.0);
    const Action target_sqrt = command.cwiseSqrt();
    if (config_.thrust_noise) {
      const double sigma = ou_sigma_per_ratio * d.thrust_noise_ratio;
      for (int i = 0; i < 4; ++i)
        thrust_noise_[i] += -ou_theta * thrust_noise_[i] + sigma * rng_.normal();
    }
    const Action max_thrust =
        d.max_motor_thrust() * Eigen::Map<const Action>(d.motor_thrust_scale.data());
    bool touched_floor = false;
    for (int s = 0; s < substeps; ++s) {
      motor_sqrt_ += motor_alpha_ * (target_sqrt - motor_sqrt_);
      const Action fraction =
          (motor_sqrt_.array().square() + command.array() * thrust_noise_.array())
              .cwiseMax(0.0)
              .cwiseMin(1.0);
      motor_thrust_ = max_thrust.cwiseProduct(fraction);
      physics_->apply_motor_forces(motor_thrust_, d);
      physics_->world->stepSimulation(physics_dt, 0, physics_dt);
      if (!physics_->state_is_finite()) return diverged_step();
      physics_->confine_to_room();
      on_floor_ = physics_->floor_contact(contact_tolerance);
      touched_floor = touched_floor || on_floor_;
    }
    crashed_ = crashed_ || touched_floor;
    ++steps_;
    const Eigen::Vector3d& goal = trajectory_.advance_to(time(), rng_);
    const Eigen::Vector3d pos = position();
    const double distance = (goal - pos).norm();
    distance_sum_ += distance;
    const Eigen::Matrix3d R = rotation();
    const double orient_cost = on_floor_ ? 1.0 : -R(2, 2);
    const double cost = distance + 0.05 * a.norm() + (on_floor_ ? 1.0 : 0.0) + orient_cost +
                        0.1 * body_angular_velocity().norm();
    Step<obs_dim, Info> result;
    result.observation = observation();
    result.reward = -physics_dt * cost;
    result.terminated = config_.end_episode_on_crash && crashed_;
    result.truncated = !result.terminated && steps_ >= max_steps_;
    result.info = info(distance);
    return result;
  }

  [[nodiscard]] int max_episode_steps() const { return max_steps_; }

  // Places the body exactly (tests, scripted starts); rotation is body -> world and must be a
  // proper rotation, angular velocity is in the body frame. The motors keep their state.
  void set_state(const Eigen::Vector3d& position, const Eigen::Vector3d& velocity,
                 const Eigen::Matrix3d& rotation, const Eigen::Vector3d& body_angular_velocity) {
    core::require(position.allFinite() && velocity.allFinite() && rotation.allFinite() &&
                      body_angular_velocity.allFinite(),
                  "Quadrotor::set_state: non-finite state (position ", position.transpose(),
                  ", velocity ", velocity.transpose(), ", angular velocity ",
                  body_angular_velocity.transpose(), "), expected finite values");
    const double orthogonality_error =
        (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).norm();
    core::require(orthogonality_error < 1e-6 && rotation.determinant() > 0.0,
                  "Quadrotor::set_state: rotation is not a proper rotation matrix (|R^T R - I| = ",
                  orthogonality_error, ", det = ", rotation.determinant(), ")");
    physics_->place(position, velocity, rotation, body_angular_velocity);
    on_floor_ = false;
    log_.mark_unreplayable();
  }

  // Holds the goal at `goal` for the rest of the episode (a static goal).
  void set_goal(const Eigen::Vector3d& goal) {
    core::require(goal.allFinite(), "Quadrotor::set_goal: goal ", goal.transpose(),
                  ", expected finite");
    trajectory_.hold(goal);
    log_.mark_unreplayable();
  }

  // Sets the motor filters as if `fractions` (normalised thrust in [0, 1]) had been commanded
  // long enough to settle.
  void set_motor_thrusts(const Action& fractions) {
    core::require(
        fractions.allFinite() && fractions.minCoeff() >= 0.0 && fractions.maxCoeff() <= 1.0,
        "Quadrotor::set_motor_thrusts: ", fractions.transpose(), ", expected values in [0, 1]");
    motor_sqrt_ = fractions.cwiseSqrt();
    log_.mark_unreplayable();
  }

  // The running episode, mid-episode included; loading replays its steps (at most an episode).
  void save_state(core::CheckpointWriter& writer, const std::string& prefix) const {
    core::require(log_.replayable(),
                  "Quadrotor::save_state: the episode was changed by set_state, "
                  "set_goal or set_motor_thrusts; expected an episode driven by reset(seed) and "
                  "step() only");
    log_.save(writer, prefix, fingerprint(), [&] { return state_digest(); });
  }

  void load_state(const core::CheckpointReader& reader, const std::string& prefix) {
    EpisodeLog<act_dim>::load(
        reader, prefix, "Quadrotor", "QuadrotorConfig", fingerprint(), max_episode_steps(),
        [&] { reset(0); },  // never saved: a quadrotor starts its first episode when built
        [&](std::uint64_t seed, const Matrix<double, act_dim, Dynamic>& actions) {
          reset(seed);
          for (Index t = 0; t < actions.cols(); ++t) {
            core::require(!diverged_, "Quadrotor::load_state: the replay of '", prefix,
                          "' diverged after ", t, " of its ", actions.cols(), " steps");
            step(actions.col(t));
          }
          return state_digest();
        });
  }

  // The action whose commands balance gravity with four equal thrusts on the episode's airframe.
  [[nodiscard]] Action hover_action() const {
    const QuadrotorDynamics& d = airframe_.dynamics;
    Action action;
    for (int i = 0; i < act_dim; ++i)
      action[i] = 2.0 * d.hover_command() / d.motor_thrust_scale[static_cast<std::size_t>(i)] - 1.0;
    return action;
  }

  [[nodiscard]] Eigen::Vector3d position() const { return physics_->position(); }
  [[nodiscard]] Eigen::Vector3d velocity() const { return physics_->velocity(); }
  [[nodiscard]] Eigen::Matrix3d rotation() const { return physics_->rotation(); }  // body -> world
  [[nodiscard]] Eigen::Vector3d body_angular_velocity() const {
    return physics_->body_angular_velocity();
  }
  [[nodiscard]] const Eigen::Vector3d& goal() const { return trajectory_.goal(); }
  [[nodiscard]] Scenario scenario() const { return trajectory_.scenario(); }
  [[nodiscard]] double time() const { return steps_ * control_dt; }
  [[nodiscard]] const Action& motor_thrusts() const { return motor_thrust_; }  // N, last substep
  [[nodiscard]] bool crashed() const { return crashed_; }
  [[nodiscard]] const Config& config() const { return config_; }
  // The running episode's airframe: the config's, or the one randomisation drew for it.
  [[nodiscard]] const QuadrotorAirframe& airframe() const { return airframe_; }

 private:
  // The stream of reset(seed)'s Rng that draws a randomised airframe.
  static constexpr std::uint64_t airframe_stream = 0x41495246;

  static int checked_max_steps(const Config& config) {
    validate(config, control_dt, highest_spawn);
    return static_cast<int>(std::lround(config.episode_seconds / control_dt));
  }
  static double motor_alpha(const QuadrotorDynamics& d) {
    return std::min(1.0, 4.0 * physics_dt / d.motor_settle_time);
  }

  void draw_airframe(std::uint64_t seed) {
    core::Rng rng = core::Rng(seed).split(airframe_stream);
    airframe_ =
        randomized_airframe({config_.dynamics, config_.sensor_noise}, config_.randomize, rng);
    motor_alpha_ = motor_alpha(airframe_.dynamics);
    btRigidBody& body = *physics_->body;
    body.setMassProps(airframe_.dynamics.mass, detail::to_bt(airframe_.dynamics.inertia));
    body.updateInertiaTensor();
  }

  [[nodiscard]] ConfigFingerprint fingerprint() const {
    ConfigFingerprint f;
    add_to_fingerprint(f, "", config_);
    return f;
  }

  // Everything a step reads, as doubles (the Rng's words bit-copied).
  [[nodiscard]] Vector<double> state_digest() const {
    const btRigidBody& body = *physics_->body;
    const btTransform& t = body.getCenterOfMassTransform();
    std::vector<double> d;
    for (int k = 0; k < 3; ++k) {
      d.push_back(t.getOrigin()[k]);
      d.push_back(body.getLinearVelocity()[k]);
      d.push_back(body.getAngularVelocity()[k]);
      for (int c = 0; c < 3; ++c) d.push_back(t.getBasis()[k][c]);
      d.push_back(trajectory_.goal()[k]);
    }
    const auto append = [&](const Action& v) { d.insert(d.end(), v.data(), v.data() + act_dim); };
    append(motor_sqrt_);
    append(thrust_noise_);
    for (const Action& pending : pending_actions_) append(pending);
    d.push_back(steps_);
    d.push_back(distance_sum_);
    d.push_back(crashed_ ? 1.0 : 0.0);
    d.push_back(on_floor_ ? 1.0 : 0.0);
    d.push_back(airframe_.dynamics.mass);
    for (const std::uint64_t word : rng_.state()) {
      double bits = 0.0;
      static_assert(sizeof bits == sizeof word);
      std::memcpy(&bits, &word, sizeof word);
      d.push_back(bits);
    }
    return Eigen::Map<const Vector<double>>(d.data(), static_cast<Index>(d.size()));
  }

  [[nodiscard]] Observation observation() {
    Observation obs;
    const Eigen::Matrix3d R = rotation();
    obs.segment<3>(0) = position() - trajectory_.goal();
    obs.segment<3>(3) = velocity();
    for (int r = 0; r < 3; ++r) obs.segment<3>(6 + 3 * r) = R.row(r).transpose();
    obs.segment<3>(15) = R.transpose() * physics_->world_angular_velocity();
    const QuadrotorSensorNoise& noise = airframe_.sensor_noise;
    if (noise.position > 0.0 || noise.velocity > 0.0 || noise.angular_velocity > 0.0)
      for (int k = 0; k < 3; ++k) {
        obs[k] += noise.position * rng_.normal();
        obs[3 + k] += noise.velocity * rng_.normal();
        obs[15 + k] += noise.angular_velocity * rng_.normal();
      }
    // Only where set, so that an airframe without bias keeps the sign of a zero rate.
    if (!noise.angular_velocity_bias.isZero(0.0)) obs.segment<3>(15) += noise.angular_velocity_bias;
    return obs;
  }

  [[nodiscard]] Info info(double distance) const {
    Info info;
    info.distance_to_goal = distance;
    info.mean_distance_to_goal = steps_ > 0 ? distance_sum_ / steps_ : distance;
    info.on_floor = on_floor_;
    info.crashed = crashed_;
    info.physics_diverged = diverged_;
    info.scenario = trajectory_.scenario();
    return info;
  }

  Step<obs_dim, Info> diverged_step() {
    diverged_ = true;
    ++steps_;
    Step<obs_dim, Info> result;
    result.observation.setZero();
    result.reward = 0.0;
    result.terminated = true;
    result.info.crashed = crashed_;
    result.info.physics_diverged = true;
    result.info.scenario = trajectory_.scenario();
    result.info.distance_to_goal = result.info.mean_distance_to_goal =
        steps_ > 1 ? distance_sum_ / (steps_ - 1) : 0.0;
    return result;
  }

  Config config_;
  int max_steps_ = 0;
  EpisodeLog<act_dim> log_;
  QuadrotorAirframe airframe_;  // of the running episode
  double motor_alpha_ = 0.0;
  std::unique_ptr<detail::QuadrotorPhysics> physics_;
  core::Rng rng_{0};
  GoalTrajectory trajectory_;
  Action motor_sqrt_ = Action::Zero();    // filter state: sqrt of the normalised thrust
  Action thrust_noise_ = Action::Zero();  // OU state
  Action motor_thrust_ = Action::Zero();  // N
  // The last action_latency + 1 actions, by step modulo that count.
  std::array<Action, max_action_latency + 1> pending_actions_{};
  int steps_ = 0;
  double distance_sum_ = 0.0;
  bool on_floor_ = false;
  bool crashed_ = false;
  bool diverged_ = false;
};

static_assert(Env<Quadrotor>);
static_assert(SnapshotEnv<Quadrotor>);

}  // namespace nasrl::env::bullet

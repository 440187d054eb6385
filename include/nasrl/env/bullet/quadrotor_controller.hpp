#pragma once
// HoverController: a scripted position controller for bullet::Quadrotor that reads only the
// observation, as a policy would. Cascaded PD: position error -> desired acceleration -> desired
// thrust axis and collective thrust; attitude error (body z towards the desired axis) and body
// rates -> torques; a fixed mixer inverts the motor layout into four thrusts. It is the scripted
// policy of the rollout example and the benchmarks, and shows in the tests that the simulated
// drone is controllable with the thrust margin and motor lag it has.

#include <algorithm>
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include "nasrl/env/bullet/quadrotor.hpp"

namespace nasrl::env::bullet {

class HoverController {
 public:
  struct Gains {
    double position = 4.0;          // 1/s^2
    double velocity = 3.0;          // 1/s
    double attitude = 120.0;        // 1/s^2, below the ~35 ms motor lag's bandwidth
    double rate = 16.0;             // 1/s
    double yaw_rate = 4.0;          // 1/s
    double max_acceleration = 6.0;  // m/s^2, lateral and vertical command limit
  };

  explicit HoverController(const QuadrotorDynamics& dynamics)
      : HoverController(dynamics, Gains{}) {}

  HoverController(const QuadrotorDynamics& dynamics, const Gains& gains)
      : dynamics_(dynamics), gains_(gains) {
    // Rows: collective thrust, roll torque (sum y F), pitch torque (-sum x F), yaw torque.
    Eigen::Matrix4d mixer;
    for (int i = 0; i < 4; ++i) {
      const auto& p = dynamics.motor_positions[static_cast<std::size_t>(i)];
      mixer(0, i) = 1.0;
      mixer(1, i) = p.y();
      mixer(2, i) = -p.x();
      mixer(3, i) = dynamics.spin[static_cast<std::size_t>(i)] * dynamics.torque_to_thrust;
    }
    unmix_ = mixer.inverse();
  }

  Quadrotor::Action action(const Quadrotor::Observation& obs) const {
    const Eigen::Vector3d error = obs.segment<3>(0);  // position - goal
    const Eigen::Vector3d velocity = obs.segment<3>(3);
    Eigen::Matrix3d R;
    for (int r = 0; r < 3; ++r) R.row(r) = obs.segment<3>(6 + 3 * r).transpose();
    const Eigen::Vector3d omega = obs.segment<3>(15);

    Eigen::Vector3d acceleration = -gains_.position * error - gains_.velocity * velocity;
    const double limit = gains_.max_acceleration;
    acceleration = acceleration.cwiseMax(-limit).cwiseMin(limit);
    acceleration.z() += dynamics_.gravity;
    const Eigen::Vector3d desired_axis = acceleration.normalized();
    const Eigen::Vector3d body_z = R.col(2);
    const double collective = dynamics_.mass * std::max(0.0, acceleration.dot(body_z));

    // Small-angle attitude error in the body frame; yaw is only damped.
    const Eigen::Vector3d tilt = R.transpose() * body_z.cross(desired_axis);
    Eigen::Vector3d torque;
    torque.x() = dynamics_.inertia.x() * (gains_.attitude * tilt.x() - gains_.rate * omega.x());
    torque.y() = dynamics_.inertia.y() * (gains_.attitude * tilt.y() - gains_.rate * omega.y());
    torque.z() = -dynamics_.inertia.z() * gains_.yaw_rate * omega.z();

    const Eigen::Vector4d thrusts =
        unmix_ * Eigen::Vector4d(collective, torque.x(), torque.y(), torque.z());
    const Eigen::Vector4d fraction =
        (thrusts / dynamics_.max_motor_thrust()).cwiseMax(0.0).cwiseMin(1.0);
    return 2.0 * fraction.array() - 1.0;
  }

 private:
  QuadrotorDynamics dynamics_;
  Gains gains_;
  Eigen::Matrix4d unmix_;
};

}  // namespace nasrl::env::bullet

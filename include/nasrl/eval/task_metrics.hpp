#pragma once
// The per-episode metrics the HyperPPO drivers judge their tasks by, for evaluate_policy and
// evaluate_all: one definition for the examples, the Python package and users. Templates on the
// env's Info, so this header needs neither Bullet nor the env headers.

#include <cmath>
#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "nasrl/core/error.hpp"
#include "nasrl/eval/evaluate.hpp"

namespace nasrl::eval {

// Quadrotor (hover and tracking): `distance_last_5s`, the mean distance to the goal over the
// episode's last 5 s (control steps of `control_dt` s, e.g. env::bullet::Quadrotor::control_dt;
// all of a shorter episode), and `crash`, 1 if the drone touched the floor in the episode.
template <class Info>
std::map<std::string, double> hover_metrics(const std::vector<Info>& infos, double control_dt) {
  core::require(std::isfinite(control_dt) && control_dt > 0, "hover_metrics: control_dt ",
                control_dt, " s, expected a finite step > 0");
  core::require(!infos.empty(), "hover_metrics: no infos, expected an episode of >= 1 step");
  const auto last_5s = static_cast<std::size_t>(std::lround(5.0 / control_dt));
  return {{"distance_last_5s",
           tail_mean(infos, last_5s, [](const Info& info) { return info.distance_to_goal; })},
          {"crash", infos.back().crashed ? 1.0 : 0.0}};
}

// The same for an env type E with E::control_dt and E::Info (env::bullet::Quadrotor), as a
// function evaluate_policy can take: eval::hover_metrics_of<Quadrotor>.
template <class E>
std::map<std::string, double> hover_metrics_of(const std::vector<typename E::Info>& infos) {
  return hover_metrics(infos, E::control_dt);
}

// Walker: `fall`, 1 if the episode ended in a fall, and `x_distance`, how far the hull got (m).
template <class Info>
std::map<std::string, double> walker_metrics(const std::vector<Info>& infos) {
  core::require(!infos.empty(), "walker_metrics: no infos, expected an episode of >= 1 step");
  return {{"fall", infos.back().fell ? 1.0 : 0.0}, {"x_distance", infos.back().x_distance}};
}

}  // namespace nasrl::eval

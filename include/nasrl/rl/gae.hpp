#pragma once
// Generalised advantage estimation over a (T x N) rollout, one column per environment.
// next_values(t, i) is the value of the state after step t: the next step's value inside an
// episode, V(final observation) when the episode was truncated by the time limit, and 0 when it
// terminated. episode_ends(t, i) != 0 cuts the GAE trace at episode boundaries.

#include <Eigen/Core>

#include "nasrl/core/error.hpp"

namespace nasrl::rl {

template <class R, class V, class NV, class E, class A, class Ret>
void gae(const Eigen::MatrixBase<R>& rewards, const Eigen::MatrixBase<V>& values,
         const Eigen::MatrixBase<NV>& next_values, const Eigen::MatrixBase<E>& episode_ends,
         double gamma, double lambda, Eigen::MatrixBase<A>& advantages,
         Eigen::MatrixBase<Ret>& returns) {
  const Eigen::Index steps = rewards.rows();
  const Eigen::Index envs = rewards.cols();
  auto same_shape = [&](const auto& m, const char* name) {
    core::require(m.rows() == steps && m.cols() == envs, "gae: ", name, " is ", m.rows(), "x",
                  m.cols(), ", expected ", steps, "x", envs, " like rewards");
  };
  same_shape(values, "values");
  same_shape(next_values, "next_values");
  same_shape(episode_ends, "episode_ends");
  same_shape(advantages, "advantages");
  same_shape(returns, "returns");
  core::require(gamma >= 0 && gamma <= 1 && lambda >= 0 && lambda <= 1, "gae: gamma ", gamma,
                " and lambda ", lambda, ", expected both in [0, 1]");
  using S = typename A::Scalar;
  for (Eigen::Index i = 0; i < envs; ++i) {
    double running = 0;
    for (Eigen::Index t = steps; t-- > 0;) {
      const bool ended = episode_ends(t, i) != 0;
      if (ended) running = 0;
      const double delta = static_cast<double>(rewards(t, i)) +
                           gamma * static_cast<double>(next_values(t, i)) -
                           static_cast<double>(values(t, i));
      running = delta + gamma * lambda * running;
      advantages(t, i) = static_cast<S>(running);
      returns(t, i) =
          static_cast<typename Ret::Scalar>(running + static_cast<double>(values(t, i)));
    }
  }
}

}  // namespace nasrl::rl

#include <catch2/catch.hpp>
#include <cmath>
#include <nasrl/core/rng.hpp>
#include <nasrl/eval/smoothness.hpp>
#include <nasrl/eval/sparsity.hpp>
#include <nasrl/nn/dense.hpp>
#include <nasrl/nn/sparse/regularisation.hpp>
#include <vector>

using namespace nasrl;

TEST_CASE("unit and layer sparsity on hand-made matrices", "[nn_sparse][metrics]") {
  Matrix<double> w(3, 5);
  w << 1.0, -0.5, 0.09, 0.1, -0.05,  // 0.09 and -0.05 < 0.1 * 1; 0.1 is not below: 2/5
      0.0, 0.0, 0.0, 0.0, 0.0,       // no input considered: 1
      -2.0, 2.0, 0.3, -0.25, 1.0;    // 0.3 >= 0.2, -0.25 >= 0.2... none below 0.2: 0
  REQUIRE(eval::unit_sparsity(w.row(0)) == Approx(0.4));
  REQUIRE(eval::unit_sparsity(w.row(1)) == 1.0);
  REQUIRE(eval::unit_sparsity(w.row(2)) == 0.0);
  REQUIRE(eval::layer_sparsity(w) == Approx((0.4 + 1.0 + 0.0) / 3));
  REQUIRE(eval::zero_fraction(w) == Approx(5.0 / 15));
  // a float matrix gives the same
  REQUIRE(eval::layer_sparsity(w.cast<float>()) == Approx((0.4 + 1.0) / 3));
  REQUIRE_THROWS_AS(eval::layer_sparsity(Matrix<double>(0, 3)), nasrl::Error);
}

TEST_CASE("count_falls counts the episodes whose final info says fell", "[nn_sparse][metrics]") {
  struct Info {
    bool fell;
  };
  const std::vector<Info> infos{{true}, {false}, {true}, {false}, {false}};
  REQUIRE(eval::count_falls(infos) == 2);
}

namespace {
// x(t) = 10 tau^3 - 15 tau^4 + 6 tau^5, tau = t / duration (Flash & Hogan minimum jerk).
Eigen::VectorXd minimum_jerk(Index samples, double duration, double amplitude) {
  Eigen::VectorXd x(samples);
  for (Index k = 0; k < samples; ++k) {
    const double tau = static_cast<double>(k) / static_cast<double>(samples - 1);
    x(k) = amplitude * (10 * std::pow(tau, 3) - 15 * std::pow(tau, 4) + 6 * std::pow(tau, 5));
  }
  (void)duration;
  return x;
}
}  // namespace

TEST_CASE("LDLJ of a minimum-jerk profile is ln 204.8, independent of duration and amplitude",
          "[nn_sparse][metrics]") {
  const Index n = 2001;
  for (const double duration : {1.0, 4.0}) {
    for (const double amplitude : {1.0, -0.3}) {
      const double dt = duration / static_cast<double>(n - 1);
      const auto value = eval::log_dimensionless_jerk(minimum_jerk(n, duration, amplitude), dt);
      REQUIRE(value);
      REQUIRE(*value == Approx(std::log(204.8)).margin(0.01));
    }
  }
}

TEST_CASE("LDLJ: a noisy profile is jerkier than the minimum-jerk one; still signals skipped",
          "[nn_sparse][metrics]") {
  const Index n = 501;
  const double dt = 0.02;
  const Eigen::VectorXd smooth = minimum_jerk(n, dt * (n - 1), 1.0);
  core::Rng rng{3};
  Eigen::VectorXd noisy = smooth;
  for (Index k = 0; k < n; ++k) noisy(k) += 0.01 * rng.normal();
  const double smooth_ldlj = *eval::log_dimensionless_jerk(smooth, dt);
  const double noisy_ldlj = *eval::log_dimensionless_jerk(noisy, dt);
  REQUIRE(noisy_ldlj > smooth_ldlj + 5);  // lower is smoother (the seed's sign)

  Matrix<double> episode(3, n);
  episode.row(0) = smooth.transpose();
  episode.row(1) = noisy.transpose();
  episode.row(2).setConstant(0.7);  // a motor that never moves
  const auto result = eval::mean_ldlj({episode, episode}, dt);
  REQUIRE(result.trajectories == 4);
  REQUIRE(result.skipped == 2);
  REQUIRE(result.mean_ldlj == Approx((smooth_ldlj + noisy_ldlj) / 2));
  REQUIRE_FALSE(eval::log_dimensionless_jerk(episode.row(2), dt).has_value());
  REQUIRE_THROWS_WITH(eval::log_dimensionless_jerk(Eigen::VectorXd::Zero(3), dt),
                      Catch::Contains("3 samples, expected >= 4"));
}

TEST_CASE("L1 adds lambda * sign(w) to the weight gradients and returns the penalty",
          "[nn_sparse][metrics]") {
  nn::Dense<double, 3, 2> a, b;
  a.weight.value << 1.0, -2.0, 0.0, 0.5, 0.0, -0.25;
  b.weight.value << 1.0, 1.0, 1.0, 1.0, 1.0, 1.0;
  a.bias.value << 5.0, 5.0;
  const double penalty = nn::sparse::add_l1_penalty(0.1, a, b);
  REQUIRE(penalty == Approx(0.1 * (3.75 + 6.0)));
  Matrix<double> expected(2, 3);
  expected << 0.1, -0.1, 0.0, 0.1, 0.0, -0.1;
  REQUIRE((a.weight.grad - expected).cwiseAbs().maxCoeff() < 1e-15);
  REQUIRE(a.bias.grad.isZero());
  REQUIRE_THROWS_WITH(nn::sparse::add_l1_penalty(-1.0, a), Catch::Contains("lambda = -1"));
}

TEST_CASE("sparse initialisation zeroes the requested fraction and is reproducible",
          "[nn_sparse][metrics]") {
  for (const double fraction : {0.5, 0.7}) {
    nn::Dense<double, 64, 64> layer, again;
    core::Rng rng{4}, same{4};
    nn::sparse::init_sparse_orthogonal(layer, rng, std::sqrt(2.0), fraction);
    nn::sparse::init_sparse_orthogonal(again, same, std::sqrt(2.0), fraction);
    REQUIRE(layer.weight.value == again.weight.value);
    REQUIRE(eval::zero_fraction(layer.weight.value) == Approx(fraction).margin(1.0 / 4096));
    // the zeroed weights still get gradients
    layer.forward(Matrix<double>::Ones(64, 2));
    layer.backward(Matrix<double>::Ones(64, 2));
    REQUIRE((layer.weight.grad.array() != 0).all());
  }
}

#include <catch2/catch.hpp>
#include <cmath>
#include <nasrl/core/adam.hpp>
#include <nasrl/core/thread_pool.hpp>

using nasrl::core::Adam;
using nasrl::core::AdamConfig;
using nasrl::core::Param;

namespace {
struct TwoParams {
  Param<double, nasrl::Dynamic, 1> a{2, 1};
  Param<double> b{1, 1};
  template <class F>
  void visit_params(F&& f) {
    f(a);
    f(b);
  }
};
// Longer than one chunk of GradNormClipper, so that the norm is a sum of several partial sums.
struct LongParams {
  Param<float, nasrl::Dynamic, 1> p{700'000, 1};
  Param<float, nasrl::Dynamic, 1> q{3, 1};
  template <class F>
  void visit_params(F&& f) {
    f(p);
    f(q);
  }
};
struct OneParam {
  Param<double, nasrl::Dynamic, 1> p{1, 1};
  template <class F>
  void visit_params(F&& f) {
    f(p);
  }
};
}  // namespace

TEST_CASE("Adam matches a hand-computed two-step update", "[adam]") {
  OneParam model;
  auto& p = model.p;
  p.value(0, 0) = 1.0;
  Adam adam{AdamConfig{.learning_rate = 0.1, .beta1 = 0.9, .beta2 = 0.999, .epsilon = 1e-6}};
  // step 1, g = 0.5: m = 0.05, v = 0.00025, mhat = 0.5, vhat = 0.25 -> delta = 0.1*0.5/(0.5+1e-6)
  p.grad(0, 0) = 0.5;
  adam.step(model);
  const double after1 = 1.0 - 0.1 * 0.5 / (0.5 + 1e-6);
  REQUIRE(p.value(0, 0) == Approx(after1).epsilon(1e-12));
  // step 2, g = -1: m = 0.045 - 0.1 = -0.055, v = 0.00024975 + 0.001 = 0.00124975
  p.grad(0, 0) = -1.0;
  adam.step(model);
  const double m = 0.9 * 0.05 + 0.1 * -1.0;
  const double v = 0.999 * 0.00025 + 0.001 * 1.0;
  const double mhat = m / (1 - 0.81);
  const double vhat = v / (1 - 0.999 * 0.999);
  REQUIRE(p.value(0, 0) == Approx(after1 - 0.1 * mhat / (std::sqrt(vhat) + 1e-6)).epsilon(1e-12));
  REQUIRE(adam.steps() == 2);
}

TEST_CASE("Adam keeps each parameter's moments, also across steps that leave it out", "[adam]") {
  // A parameter stepped only every other time (VSD's log-std of an architecture not sampled)
  // continues from its own moments, not from zero and not from another parameter's.
  OneParam often, sometimes;
  Adam adam{AdamConfig{.learning_rate = 0.1}};
  REQUIRE(adam.find_moments(often.p) == nullptr);
  often.p.grad(0, 0) = 1.0;
  sometimes.p.grad(0, 0) = -2.0;
  adam.step(often, sometimes);
  adam.step(often);
  adam.step(often, sometimes);
  REQUIRE(adam.find_moments(often.p)->m(0, 0) == Approx(0.1 * (1 + 0.9 + 0.81)).epsilon(1e-12));
  REQUIRE(adam.find_moments(sometimes.p)->m(0, 0) == Approx(-0.2 * (1 + 0.9)).epsilon(1e-12));
  REQUIRE(adam.find_moments(sometimes.p)->v(0, 0) ==
          Approx(4 * 0.001 * (1 + 0.999)).epsilon(1e-12));
}

TEST_CASE("Adam refuses a parameter whose shape changed under its moments", "[adam]") {
  OneParam model;
  Adam adam;
  adam.step(model);
  model.p.resize(3, 1);
  REQUIRE_THROWS_WITH(adam.step(model), Catch::Contains("is 3x1 but its moments are 1x1"));
  adam.clear_moments();
  adam.step(model);
  REQUIRE(adam.find_moments(model.p)->m.rows() == 3);
}

TEST_CASE("Adam on a pool steps bitwise as on the calling thread", "[adam]") {
  auto fill = [](LongParams& model, int step) {
    for (auto* param : {&model.p, &model.q})
      for (nasrl::Index i = 0; i < param->size(); ++i)
        param->grad(i) = std::sin(0.001f * static_cast<float>(i + 7 * step));
  };
  LongParams serial_model, pooled_model;
  Adam serial{AdamConfig{.learning_rate = 0.01}}, pooled{AdamConfig{.learning_rate = 0.01}};
  nasrl::core::ThreadPool pool(2);
  for (int step = 0; step < 3; ++step) {
    fill(serial_model, step);
    fill(pooled_model, step);
    serial.step_and_zero_grad(serial_model);
    pooled.step_and_zero_grad(pool, pooled_model);
  }
  REQUIRE(pooled_model.p.value == serial_model.p.value);
  REQUIRE(pooled_model.q.value == serial_model.q.value);
  REQUIRE(pooled.find_moments(pooled_model.p)->v == serial.find_moments(serial_model.p)->v);
  REQUIRE(pooled_model.p.grad.isZero(0));
}

TEST_CASE("decoupled weight decay shrinks parameters with zero gradient", "[adam]") {
  TwoParams model;
  model.a.value << 2.0, -2.0;
  Adam adam{AdamConfig{.learning_rate = 0.1, .weight_decay = 0.5}};
  adam.step(model);
  REQUIRE(model.a.value(0) == Approx(2.0 * (1 - 0.05)));
  REQUIRE(model.a.value(1) == Approx(-2.0 * (1 - 0.05)));
}

TEST_CASE("global gradient clipping scales all gradients to the max norm", "[adam]") {
  TwoParams model;
  model.a.grad << 3.0, 0.0;
  model.b.grad(0, 0) = 4.0;
  REQUIRE(nasrl::core::global_grad_norm(model) == Approx(5.0));
  const double before = nasrl::core::clip_grad_norm(1.0, model);
  REQUIRE(before == Approx(5.0));
  REQUIRE(nasrl::core::global_grad_norm(model) == Approx(1.0).epsilon(1e-9));
  REQUIRE(model.a.grad(0) == Approx(0.6).epsilon(1e-9));
  REQUIRE(nasrl::core::clip_grad_norm(10.0, model) == Approx(1.0).epsilon(1e-9));
  REQUIRE(model.a.grad(0) == Approx(0.6).epsilon(1e-9));
}

TEST_CASE("gradient clipping on a pool gives bitwise the same result for any thread count",
          "[adam]") {
  auto clipped = [](int threads, double& norm) {
    LongParams model;
    for (nasrl::Index i = 0; i < model.p.grad.size(); ++i)
      model.p.grad(i) = static_cast<float>(std::sin(0.001 * static_cast<double>(i)));
    model.q.grad << 1.0f, 2.0f, 3.0f;
    nasrl::core::ThreadPool pool(threads);
    nasrl::core::GradNormClipper clipper;
    norm = clipper.clip(pool, 1.0, model);
    return Eigen::VectorXf(model.p.grad);
  };
  double reference = 14.0;
  for (nasrl::Index i = 0; i < 700'000; ++i)
    reference += std::pow(static_cast<float>(std::sin(0.001 * static_cast<double>(i))), 2);
  double norm1 = 0, norm3 = 0;
  const auto one = clipped(1, norm1);
  REQUIRE(norm1 == Approx(std::sqrt(reference)).epsilon(1e-5));
  REQUIRE(clipped(3, norm3) == one);
  REQUIRE(norm3 == norm1);
  REQUIRE(one.norm() == Approx(1.0).epsilon(1e-4));
}

TEST_CASE("invalid optimiser settings name the value", "[adam]") {
  REQUIRE_THROWS_WITH(Adam(AdamConfig{.beta1 = 1.0}), Catch::Contains("beta1 = 1"));
  REQUIRE_THROWS_WITH(Adam(AdamConfig{.epsilon = 0.0}), Catch::Contains("epsilon = 0"));
  Adam adam;
  REQUIRE_THROWS_WITH(adam.set_learning_rate(NAN), Catch::Contains("nan"));
}

TEST_CASE("learning-rate schedules", "[adam]") {
  using nasrl::core::LearningRateSchedule;
  using nasrl::core::Schedule;
  const LearningRateSchedule constant{Schedule::constant, 1e-3, 0.0};
  const LearningRateSchedule linear{Schedule::linear, 1e-3, 0.0};
  REQUIRE(constant.at(0.7) == 1e-3);
  REQUIRE(linear.at(0.0) == Approx(1e-3));
  REQUIRE(linear.at(0.25) == Approx(0.75e-3));
  REQUIRE(linear.at(1.0) == Approx(0.0).margin(1e-15));
  REQUIRE_THROWS_WITH(linear.at(1.5), Catch::Contains("progress = 1.5"));
  REQUIRE(nasrl::core::schedule_from_string("linear") == Schedule::linear);
  REQUIRE_THROWS_WITH(nasrl::core::schedule_from_string("cosine"), Catch::Contains("'cosine'"));
}

#include <catch2/catch.hpp>
#include <nasrl/core/adam.hpp>
#include <nasrl/core/rng.hpp>
#include <nasrl/core/thread_pool.hpp>

using nasrl::Index;
using nasrl::core::Adam;
using nasrl::core::AdamConfig;
using nasrl::core::Param;

namespace {
// A small tensor and a large one (several pooled chunks of 2^18 entries).
struct Model {
  Param<float> small{3, 2};
  Param<float> large{600'000, 1};
  template <class F>
  void visit_params(F&& f) {
    f(small);
    f(large);
  }
};

void fill(Model& model, nasrl::core::Rng& rng, bool values) {
  model.visit_params([&](auto& param) {
    for (Index i = 0; i < param.size(); ++i) {
      const auto x = static_cast<float>(rng.uniform(-1.0, 1.0));
      if (values)
        param.value.data()[i] = x;
      else
        param.grad.data()[i] = x;
    }
  });
}

void require_equal(Model& a, const Adam& adam_a, Model& b, const Adam& adam_b) {
  REQUIRE(a.small.value == b.small.value);
  REQUIRE(a.large.value == b.large.value);
  REQUIRE(adam_a.find_moments(a.small)->m == adam_b.find_moments(b.small)->m);
  REQUIRE(adam_a.find_moments(a.large)->v == adam_b.find_moments(b.large)->v);
}

enum class Path { step, step_and_zero_grad, pooled };

// Trains `scaled` (lr, every param's scale s) and `reference` (lr * s, scale 1) on the same
// gradients through one of Adam's code paths.
void run(Path path, double scale, double weight_decay) {
  constexpr double lr = 0.01;
  Model scaled, reference;
  nasrl::core::Rng init(3);
  fill(scaled, init, true);
  reference.small.value = scaled.small.value;
  reference.large.value = scaled.large.value;
  scaled.visit_params([&](auto& param) { param.learning_rate_scale = scale; });
  Adam scaled_adam{AdamConfig{.learning_rate = lr, .weight_decay = weight_decay}};
  Adam reference_adam{AdamConfig{.learning_rate = lr * scale, .weight_decay = weight_decay}};
  nasrl::core::ThreadPool pool(2);
  nasrl::core::Rng grads(5);
  for (int step = 0; step < 4; ++step) {
    nasrl::core::Rng same = grads.split(std::uint64_t(step));
    fill(scaled, same, false);
    reference.small.grad = scaled.small.grad;
    reference.large.grad = scaled.large.grad;
    switch (path) {
      case Path::step:
        scaled_adam.step(scaled);
        reference_adam.step(reference);
        break;
      case Path::step_and_zero_grad:
        scaled_adam.step_and_zero_grad(scaled);
        reference_adam.step_and_zero_grad(reference);
        break;
      case Path::pooled:
        scaled_adam.step_and_zero_grad(pool, scaled);
        reference_adam.step_and_zero_grad(pool, reference);
        break;
    }
    require_equal(scaled, scaled_adam, reference, reference_adam);
  }
}
}  // namespace

TEST_CASE("a parameter with learning_rate_scale s moves exactly as with learning rate lr * s",
          "[adam]") {
  const double scale = GENERATE(0.0, 0.25, 3.0);
  const double weight_decay = GENERATE(0.0, 0.1);
  INFO("scale " << scale << ", weight decay " << weight_decay);
  SECTION("step") {
    run(Path::step, scale, weight_decay);
  }
  SECTION("step_and_zero_grad") {
    run(Path::step_and_zero_grad, scale, weight_decay);
  }
  SECTION("thread-pooled step_and_zero_grad") {
    run(Path::pooled, scale, weight_decay);
  }
}

TEST_CASE("learning_rate_scale applies per parameter: scale 0 freezes one tensor only", "[adam]") {
  Model model;
  nasrl::core::Rng rng(11);
  fill(model, rng, true);
  fill(model, rng, false);
  model.small.learning_rate_scale = 0.0;
  const auto small_before = model.small.value;
  const auto large_before = model.large.value;
  Adam adam{AdamConfig{.learning_rate = 0.1}};
  adam.step(model);
  REQUIRE(model.small.value == small_before);
  REQUIRE((model.large.value - large_before).cwiseAbs().minCoeff() > 0.0f);
}

TEST_CASE("a negative or non-finite learning_rate_scale is rejected, naming the value", "[adam]") {
  Model model;
  model.large.learning_rate_scale = -2.0;
  Adam adam;
  REQUIRE_THROWS_WITH(adam.step(model), Catch::Contains("learning_rate_scale -2"));
}

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <nasrl/env/pendulum.hpp>
#include <nasrl/rl/finetune.hpp>
#include <nasrl/rl/hyper_ppo.hpp>
#include <set>

#include "../support/test_config.hpp"

using namespace nasrl;

namespace {
rl::PpoConfig small_config() {
  rl::PpoConfig config = test_config(8, 16, 2);
  config.meta_batch = 4;
  return config;
}

// Deterministic mean return of one architecture's estimated policy.
template <class Trainer>
double evaluate(Trainer& trainer, const arch::Architecture& arch, int episodes) {
  auto policy = trainer.ghn().estimate(arch);
  env::Pendulum pendulum;
  Batch<float, 3> x(3, 1);
  double total = 0;
  for (int e = 0; e < episodes; ++e) {
    auto obs = pendulum.reset(5000 + static_cast<std::uint64_t>(e));
    for (;;) {
      trainer.obs_norm().normalize(obs, x);
      const auto step = pendulum.step(policy.forward(x).col(0).template cast<double>());
      total += step.reward;
      obs = step.observation;
      if (step.truncated || step.terminated) break;
    }
  }
  return total / episodes;
}
}  // namespace

TEST_CASE("every minibatch slice holds only its own architecture's samples", "[hyperppo]") {
  const auto space = arch::SearchSpace::mlp({4, 8, 16}, 2);
  const rl::PpoConfig config = small_config();
  env::VecEnv<env::Pendulum> envs(config.num_envs, 2, 1);
  rl::HyperPpo<env::Pendulum, 2> trainer(config, space, envs, core::Rng{3});
  long slices = 0;
  trainer.observe_slices([&](std::size_t group, const Batch<float, 5>& inputs) {
    Vector<float, 2> expected;
    trainer.actor().critic_features(group, expected);
    for (Index j = 0; j < inputs.cols(); ++j) REQUIRE(inputs.col(j).tail<2>() == expected);
    REQUIRE(inputs.cols() == 16 * 2 / 2);  // T * envs-per-architecture / minibatches
    ++slices;
  });
  trainer.train(3 * 128);
  REQUIRE(slices == 3 * 4 * 2 * 2);  // iterations * architectures * minibatches * epochs
  const auto& sampled = trainer.actor().sampled();
  REQUIRE(std::set<std::size_t>(sampled.begin(), sampled.end()).size() == sampled.size());
}

TEST_CASE("the critic reads each sampled architecture's widths as the GHN encodes them",
          "[hyperppo]") {
  const auto space = arch::SearchSpace::mlp({4, 8, 16}, 2);
  const rl::PpoConfig config = small_config();
  env::VecEnv<env::Pendulum> envs(config.num_envs, 2, 1);
  rl::HyperPpo<env::Pendulum, 3> trainer(config, space, envs, core::Rng{3});
  trainer.train(128);
  for (std::size_t m = 0; m < trainer.actor().groups(); ++m) {
    const auto& widths = space.at(trainer.actor().architecture_id(m)).widths();
    Vector<float, 3> features;
    trainer.actor().critic_features(m, features);
    INFO("architecture " << space.at(trainer.actor().architecture_id(m)).to_string());
    for (std::size_t d = 0; d < 3; ++d) {
      const double expected =
          d < widths.size() ? (std::log2(static_cast<double>(widths[d])) + 1) / 5.0 : 0.0;
      CHECK(features[static_cast<Index>(d)] == Approx(expected));
    }
  }
}

TEST_CASE("VSD updates only the sampled architectures' log-stds", "[hyperppo]") {
  const auto space = arch::SearchSpace::mlp({4, 8, 16}, 2);
  rl::PpoConfig config = small_config();
  config.std_mode = rl::StdMode::vsd;
  env::VecEnv<env::Pendulum> envs(config.num_envs, 2, 1);
  rl::HyperPpo<env::Pendulum, 2> trainer(config, space, envs, core::Rng{4});
  REQUIRE(trainer.log_std().count() == space.size());
  std::vector<float> before;
  for (std::size_t a = 0; a < space.size(); ++a) before.push_back(trainer.log_std().of(a).value[0]);
  trainer.train(128);
  const auto& sampled = trainer.actor().sampled();
  for (std::size_t a = 0; a < space.size(); ++a) {
    const bool was_sampled = std::find(sampled.begin(), sampled.end(), a) != sampled.end();
    INFO("architecture " << a << (was_sampled ? " sampled" : " not sampled"));
    if (was_sampled)
      REQUIRE(trainer.log_std().of(a).value[0] != before[a]);
    else
      REQUIRE(trainer.log_std().of(a).value[0] == before[a]);
  }
}

namespace {
template <class Policy>
std::vector<Matrix<float>> parameter_values(Policy policy) {
  std::vector<Matrix<float>> values;
  policy.visit_params([&](auto& param) { values.emplace_back(param.value); });
  return values;
}
}  // namespace

TEST_CASE("fine-tuning starts from exactly the GHN's estimate and normaliser", "[hyperppo]") {
  const auto space = arch::SearchSpace::mlp({4, 8, 16}, 2);
  rl::PpoConfig config = small_config();
  config.std_mode = rl::StdMode::vsd;
  env::VecEnv<env::Pendulum> envs(config.num_envs, 2, 1);
  rl::HyperPpo<env::Pendulum, 2> trainer(config, space, envs, core::Rng{4});
  trainer.train(3 * 128);
  const arch::Architecture arch = space.at(7);
  REQUIRE(trainer.log_std().of(7).value != trainer.log_std().of(0).value);

  env::VecEnv<env::Pendulum> tune_envs(config.num_envs, 9, 1);
  rl::Ppo<env::Pendulum> ppo(rl::finetune_config(config, arch), tune_envs, core::Rng{5});
  rl::start_from_estimate(ppo, trainer, arch, rl::StartingLogStd::search);
  CHECK(ppo.policy().hidden_widths() == arch.widths());
  CHECK(parameter_values(ppo.policy()) == parameter_values(trainer.ghn().estimate(arch)));
  CHECK(ppo.obs_norm().count() == trainer.obs_norm().count());
  CHECK(ppo.obs_norm().mean() == trainer.obs_norm().mean());
  CHECK(ppo.obs_norm().variance() == trainer.obs_norm().variance());
  CHECK(ppo.log_std().of(0).value == trainer.log_std().of(7).value);
  // By default the exploration noise starts as PPO's from scratch.
  env::VecEnv<env::Pendulum> other_envs(config.num_envs, 9, 1);
  rl::Ppo<env::Pendulum> initial_std(rl::finetune_config(config, arch), other_envs, core::Rng{5});
  rl::start_from_estimate(initial_std, trainer, arch);
  CHECK(parameter_values(initial_std.policy()) == parameter_values(ppo.policy()));
  CHECK((initial_std.log_std().of(0).value.array() == float(config.initial_log_std)).all());
  ppo.train(128);  // and it trains from there
  CHECK(parameter_values(ppo.policy()) != parameter_values(trainer.ghn().estimate(arch)));
  CHECK_THROWS_WITH(rl::start_from_estimate(ppo, trainer, arch),
                    Catch::Contains("training already started"));
}

TEST_CASE("fine-tuning refuses a PPO policy of another architecture", "[hyperppo]") {
  const auto space = arch::SearchSpace::mlp({4, 8, 16}, 2);
  const rl::PpoConfig config = small_config();
  env::VecEnv<env::Pendulum> envs(config.num_envs, 2, 1);
  rl::HyperPpo<env::Pendulum, 2> trainer(config, space, envs, core::Rng{4});
  env::VecEnv<env::Pendulum> tune_envs(config.num_envs, 9, 1);
  rl::Ppo<env::Pendulum> ppo(rl::finetune_config(config, space.at(1)), tune_envs, core::Rng{5});
  CHECK_THROWS_WITH(
      rl::start_from_estimate(ppo, trainer, space.at(7)),
      Catch::Contains("hidden widths differ from architecture " + space.at(7).to_string()));
}

TEST_CASE("HyperPPO learns Pendulum across architectures", "[hyperppo][slow]") {
  const auto space = arch::SearchSpace::mlp({4, 8, 16, 32, 64}, 2);  // 30 architectures
  // A decoder tile as wide as the space's widest layer: nothing is tiled, and the GHN has ~0.55 M
  // parameters instead of the default's 8.5 M (whose dense Adam step dominated this test).
  constexpr ghn::GhnConfig ghn_config{.max_tile = 64};
  rl::PpoConfig config = test_config(32, 64);
  config.epochs = 8;
  config.meta_batch = 8;
  config.learning_rate = 1e-3;
  config.gamma = 0.95;
  config.value_clip = 0.0;
  env::VecEnv<env::Pendulum> envs(config.num_envs, 11, 1);
  rl::HyperPpo<env::Pendulum, 2, float, ghn_config> trainer(config, space, envs, core::Rng{5});

  core::Rng pick{99};
  std::vector<std::size_t> evaluated(space.size());
  std::iota(evaluated.begin(), evaluated.end(), 0);
  pick.shuffle(evaluated.begin(), evaluated.end());
  evaluated.resize(16);
  auto returns = [&] {
    std::vector<double> r;
    for (std::size_t a : evaluated) r.push_back(evaluate(trainer, space.at(a), 5));
    return r;
  };
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return 0.5 * (v[7] + v[8]);
  };
  const auto start = returns();
  trainer.train(500'000);
  const auto end = returns();
  const double best = *std::max_element(end.begin(), end.end());
  INFO("median before " << median(start) << ", after " << median(end) << ", best " << best);
  REQUIRE(best > -400);
  REQUIRE(median(end) > 0.6 * median(start));  // >= 40 % better (returns are negative)
}

TEST_CASE("HyperPPO gives bitwise the same parameters with 1, 2 and 3 threads", "[hyperppo]") {
  const auto space = arch::SearchSpace::mlp({4, 8, 16}, 2);
  auto run = [&](int threads) {
    rl::PpoConfig config = small_config();
    config.env_threads = threads;
    env::VecEnv<env::Pendulum> envs(config.num_envs, 2, threads);
    rl::HyperPpo<env::Pendulum, 2> trainer(config, space, envs, core::Rng{6});
    trainer.train(3 * 128);
    std::vector<Matrix<float>> values;
    trainer.ghn().visit_params([&](const auto& p) { values.push_back(p.value); });
    trainer.critic().visit_params([&](auto& p) { values.push_back(p.value); });
    return values;
  };
  const auto one = run(1);
  REQUIRE(one == run(2));
  REQUIRE(one == run(3));
}

TEST_CASE("a resumed HyperPPO run draws what an uninterrupted one draws, with every sampler",
          "[hyperppo][resume]") {
  // 12 architectures, 4 per iteration: the sequential sampler's cycle ends inside the run.
  const auto space = arch::SearchSpace::mlp({4, 8, 16}, 2);
  for (const auto mode :
       {arch::SamplingMode::uniform, arch::SamplingMode::biased, arch::SamplingMode::sequential}) {
    INFO("sampler " << static_cast<int>(mode));
    rl::PpoConfig config = small_config();
    config.sampler = mode;
    const auto params = [](auto& trainer) {
      std::vector<Matrix<float>> values;
      trainer.ghn().visit_params([&](const auto& p) { values.push_back(p.value); });
      return values;
    };
    env::VecEnv<env::Pendulum> straight_envs(config.num_envs, 2, 1);
    rl::HyperPpo<env::Pendulum, 2> straight(config, space, straight_envs, core::Rng{6});
    straight.train(5 * 128);
    env::VecEnv<env::Pendulum> first_envs(config.num_envs, 2, 1);
    rl::HyperPpo<env::Pendulum, 2> first(config, space, first_envs, core::Rng{6});
    core::CheckpointWriter writer;
    first.train(5 * 128, [&](const rl::IterationStats& stats) {
      if (stats.iteration < 2) return;
      first.save_checkpoint(writer);
      first.request_stop();
    });
    env::VecEnv<env::Pendulum> resumed_envs(config.num_envs, 2, 1);
    rl::HyperPpo<env::Pendulum, 2> resumed(config, space, resumed_envs, core::Rng{6});
    resumed.train(1 * 128);  // its sampler moved on: the checkpoint must set it back
    resumed.load_checkpoint(core::CheckpointReader(writer.image(), "iteration 2"));
    resumed.train(5 * 128);
    const bool same = params(resumed) == params(straight);  // (not printed: millions of values)
    CHECK(same);
  }
}

TEST_CASE("a sequential sampler's checkpoint state is refused unless it is a permutation",
          "[hyperppo][resume]") {
  const auto space = arch::SearchSpace::mlp({4, 8}, 1);
  arch::Sampler sampler(arch::SamplingMode::sequential, space);
  core::Rng rng{3};
  sampler.sample(rng, 1);
  core::CheckpointWriter bad;
  bad.add_matrix("s/order", Matrix<double>::Constant(2, 1, 1.0));  // index 1 twice
  bad.add_int("s/position", 1);
  CHECK_THROWS_WITH(sampler.load(core::CheckpointReader(bad.image(), "bad"), "s"),
                    Catch::Contains("s/order[1] = 1, expected each index 0..1 once"));
  core::Rng again{3};
  arch::Sampler fresh(arch::SamplingMode::sequential, space);
  fresh.sample(again, 1);
  CHECK(sampler.sample(rng, 1) == fresh.sample(again, 1));  // the refused load changed nothing
}

// PpoUpdate re-estimates the policies only after an optimiser step: the ones begin_iteration
// made must already be the GHN's estimates of the sampled architectures.
TEST_CASE("GhnActor's iteration policies are the GHN's estimates, as a refresh would make them",
          "[hyperppo]") {
  const auto space = arch::SearchSpace::mlp({4, 8, 16, 64}, 3);
  constexpr ghn::GhnConfig ghn_config{.decoder_features = 16, .max_tile = 8};  // tiled layers
  core::Rng rng{3};
  rl::GhnActor<float, 3, ghn_config> actor(space, 3, 1, 4, arch::SamplingMode::biased, rng);
  core::ThreadPool pool(2);
  core::Rng sample{17};
  actor.begin_iteration(sample, pool);
  auto weights_of = [&] {
    std::vector<Matrix<float>> all;
    for (std::size_t m = 0; m < actor.groups(); ++m)
      actor.policy(m).visit_params([&](auto& p) { all.push_back(p.value); });
    return all;
  };
  std::vector<Matrix<float>> estimated;
  for (std::size_t m = 0; m < actor.groups(); ++m)
    actor.ghn().estimate(space.at(actor.architecture_id(m))).visit_params([&](auto& p) {
      estimated.push_back(p.value);
    });
  const auto made = weights_of();
  REQUIRE(made.size() == estimated.size());
  for (std::size_t i = 0; i < made.size(); ++i)
    CHECK((made[i].array() == estimated[i].array()).all());
  actor.refresh(pool);
  const auto refreshed = weights_of();
  for (std::size_t i = 0; i < made.size(); ++i)
    CHECK((refreshed[i].array() == made[i].array()).all());
}

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <nasrl/env/pendulum.hpp>
#include <nasrl/rl/ppo.hpp>
#include <string>
#include <vector>

#include "../support/corrupt_records.hpp"
#include "../support/test_config.hpp"

using namespace nasrl;

namespace {
// Pendulum whose reward turns NaN after a number of steps (a simulator gone wrong).
struct PoisonedPendulumConfig {
  int poison_after = 100;
};
class PoisonedPendulum {
 public:
  static constexpr int obs_dim = 3, act_dim = 1;
  using Observation = Vector<double, 3>;
  using Action = Vector<double, 1>;
  using Info = env::PendulumInfo;
  using Config = PoisonedPendulumConfig;
  explicit PoisonedPendulum(Config config = {}) : config_(config) {}
  Observation reset(std::uint64_t seed) { return pendulum_.reset(seed); }
  env::Step<3, Info> step(const Action& action) {
    auto result = pendulum_.step(action);
    if (++steps_ > config_.poison_after) result.reward = std::numeric_limits<double>::quiet_NaN();
    return result;
  }
  [[nodiscard]] int max_episode_steps() const { return pendulum_.max_episode_steps(); }

 private:
  Config config_;
  env::Pendulum pendulum_;
  long steps_ = 0;
};

rl::PpoConfig small_config() {
  rl::PpoConfig config = test_config(4, 32, 2);
  config.policy_hidden = {16};
  return config;
}

std::filesystem::path temp_dir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("nasrl_trainer_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}
}  // namespace

TEST_CASE("a NaN reward stops training with the iteration named; the checkpoint survives",
          "[trainer]") {
  const auto dir = temp_dir("nan");
  rl::PpoConfig config = small_config();
  config.checkpoint = (dir / "run.ckpt").string();
  config.checkpoint_every = 1;
  // 4 envs x 32 steps = 128 env steps per iteration; the poison starts at env step 100 of each env
  // (iteration 4), so iterations 1-3 complete and checkpoint.
  env::VecEnv<PoisonedPendulum> envs(config.num_envs, 3, 1);
  rl::Ppo<PoisonedPendulum> ppo(config, envs, core::Rng{1});
  REQUIRE_THROWS_AS(ppo.train(20 * 128), rl::TrainingDiverged);
  try {
    ppo.train(20 * 128);
  } catch (const rl::TrainingDiverged& error) {
    REQUIRE_THAT(error.what(), Catch::Contains("iteration 4") || Catch::Contains("iteration 5"));
  }
  REQUIRE(ppo.iteration() == 3);
  core::CheckpointReader reader(config.checkpoint);
  REQUIRE(reader.read_int("trainer/iteration") == 3);
  std::filesystem::remove_all(dir);
}

TEST_CASE("a corrupted checkpoint is refused and the trainer state is untouched", "[trainer]") {
  const auto dir = temp_dir("corrupt");
  const rl::PpoConfig config = small_config();
  env::VecEnv<env::Pendulum> envs(config.num_envs, 3, 1);
  rl::Ppo<env::Pendulum> ppo(config, envs, core::Rng{1});
  ppo.train(2 * 128);
  const auto good = dir / "good.ckpt";
  ppo.save_checkpoint(good);
  const auto bad = dir / "bad.ckpt";
  std::filesystem::copy_file(good, bad);
  {
    std::fstream file(bad, std::ios::in | std::ios::out | std::ios::binary);
    file.seekp(100);
    file.put('\x55');
  }
  const Matrix<float> before = ppo.policy().weight(0).value;
  REQUIRE_THROWS_WITH(ppo.load_checkpoint(bad), Catch::Contains("checksum mismatch"));
  REQUIRE(ppo.policy().weight(0).value == before);
  REQUIRE(ppo.iteration() == 2);
  std::filesystem::resize_file(bad, 50);
  REQUIRE_THROWS_WITH(ppo.load_checkpoint(bad), Catch::Contains("truncated"));
  REQUIRE_NOTHROW(ppo.load_checkpoint(good));

  // A checkpoint of a different architecture is refused by shape.
  rl::PpoConfig other = config;
  other.policy_hidden = {8};
  rl::Ppo<env::Pendulum> different(other, envs, core::Rng{1});
  REQUIRE_THROWS_WITH(different.load_checkpoint(good), Catch::Contains("shape"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("each corrupted record of a trainer checkpoint is refused, the trainer unchanged",
          "[trainer]") {
  const rl::PpoConfig config = small_config();
  env::VecEnv<env::Pendulum> source_envs(config.num_envs, 3, 1), target_envs(config.num_envs, 4, 1);
  rl::Ppo<env::Pendulum> source(config, source_envs, core::Rng{1});
  source.train(2 * 128);
  rl::Ppo<env::Pendulum> target(config, target_envs, core::Rng{2});
  target.train(128);  // mid-episode, other weights, other counters
  auto image_of = [](rl::Ppo<env::Pendulum>& ppo) {
    core::CheckpointWriter writer;
    ppo.save_checkpoint(writer);
    return writer.image();
  };
  const std::vector<unsigned char> good = image_of(source);
  // The source's records, each corrupted in turn, loaded into the target.
  const int refused = nasrl_test::check_refused_loads_change_nothing(
      good, [&] { return image_of(target); },
      [&](const core::CheckpointReader& reader) { target.load_checkpoint(reader); },
      {"trainer/recent_episodes"});
  const core::CheckpointReader reader(good, "good");
  REQUIRE(refused == 3 * static_cast<int>(reader.record_names().size()) - 1);
  target.load_checkpoint(reader);
  REQUIRE(image_of(target) == good);
}

TEST_CASE("trainer writes a CSV log with one row per iteration", "[trainer]") {
  const auto dir = temp_dir("csv");
  rl::PpoConfig config = small_config();
  config.csv_log = (dir / "log.csv").string();
  env::VecEnv<env::Pendulum> envs(config.num_envs, 3, 1);
  rl::Ppo<env::Pendulum> ppo(config, envs, core::Rng{1});
  int calls = 0;
  ppo.train(3 * 128, [&](const rl::IterationStats& stats) {
    ++calls;
    REQUIRE(stats.iteration == calls);
    REQUIRE(stats.env_steps == calls * 128);
  });
  REQUIRE(calls == 3);
  std::ifstream in(config.csv_log);
  std::string line;
  int lines = 0;
  while (std::getline(in, line)) ++lines;
  REQUIRE(lines == 4);
  std::filesystem::remove_all(dir);
}

namespace {
// The first column of every row after the header.
std::vector<std::string> logged_iterations(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> firsts;
  std::string line;
  for (bool header = true; std::getline(in, line); header = false)
    if (!header) firsts.push_back(line.substr(0, line.find(',')));
  return firsts;
}
}  // namespace

TEST_CASE("a trainer resumed from a checkpoint logs each iteration once", "[trainer][resume]") {
  const auto dir = temp_dir("csv_resume");
  rl::PpoConfig config = small_config();
  config.csv_log = (dir / "log.csv").string();
  config.checkpoint = (dir / "run.ckpt").string();
  config.checkpoint_every = 2;
  const auto kept = dir / "iteration2.ckpt";
  {
    env::VecEnv<env::Pendulum> envs(config.num_envs, 3, 1);
    rl::Ppo<env::Pendulum> first(config, envs, core::Rng{1});
    // Iteration 3 runs after the checkpoint of iteration 2: a kill now would resume from there.
    first.train(3 * 128, [&](const rl::IterationStats& stats) {
      if (stats.iteration == 3) std::filesystem::copy_file(config.checkpoint, kept);
    });
  }
  std::ofstream(config.csv_log, std::ios::app) << "4,0.5";  // a row torn by the kill
  REQUIRE(logged_iterations(config.csv_log) == std::vector<std::string>{"1", "2", "3", "4"});
  env::VecEnv<env::Pendulum> envs(config.num_envs, 3, 1);
  rl::Ppo<env::Pendulum> resumed(config, envs, core::Rng{1});
  resumed.load_checkpoint(kept);
  CHECK(logged_iterations(config.csv_log) == std::vector<std::string>{"1", "2"});
  resumed.train(4 * 128);
  CHECK(logged_iterations(config.csv_log) == std::vector<std::string>{"1", "2", "3", "4"});
  std::filesystem::remove_all(dir);
}

TEST_CASE("a damaged CSV log refuses the load and changes neither trainer nor log",
          "[trainer][resume]") {
  const auto dir = temp_dir("csv_damaged");
  rl::PpoConfig config = small_config();
  config.checkpoint = (dir / "run.ckpt").string();
  env::VecEnv<env::Pendulum> source_envs(config.num_envs, 3, 1), target_envs(config.num_envs, 4, 1);
  rl::Ppo<env::Pendulum> source(config, source_envs, core::Rng{1});
  source.train(2 * 128);
  config.csv_log = (dir / "log.csv").string();
  const std::string damaged = "iteration,env_steps\n1,128\n#2,256\n";
  std::ofstream(config.csv_log) << damaged;
  rl::Ppo<env::Pendulum> target(config, target_envs, core::Rng{2});
  const auto image = [&] {
    core::CheckpointWriter writer;
    target.save_checkpoint(writer);
    return writer.image();
  };
  const std::vector<unsigned char> before = image();
  REQUIRE_THROWS_WITH(target.load_checkpoint(config.checkpoint),
                      Catch::Contains("line 3 starts with '#2'"));
  CHECK(image() == before);
  std::ifstream in(config.csv_log);
  CHECK(std::string(std::istreambuf_iterator<char>(in), {}) == damaged);
  std::filesystem::remove_all(dir);
}

TEST_CASE("training for the largest step count runs until the callback stops it", "[trainer]") {
  rl::PpoConfig config = small_config();
  env::VecEnv<env::Pendulum> envs(config.num_envs, 3, 1);
  rl::Ppo<env::Pendulum> ppo(config, envs, core::Rng{1});
  int calls = 0;
  ppo.train(std::numeric_limits<long>::max(), [&](const rl::IterationStats&) {
    if (++calls == 2) ppo.request_stop();
  });
  CHECK(calls == 2);
  CHECK(ppo.iteration() == 2);
}

TEST_CASE("an iteration's checkpoint is written after its callback", "[trainer][resume]") {
  // What the callback logs for an iteration (e.g. DARTS' α rows) must be on disk before a
  // checkpoint that a run killed a moment later resumes from.
  const auto dir = temp_dir("callback_order");
  rl::PpoConfig config = small_config();
  config.checkpoint = (dir / "run.ckpt").string();
  config.checkpoint_every = 1;
  env::VecEnv<env::Pendulum> envs(config.num_envs, 3, 1);
  rl::Ppo<env::Pendulum> ppo(config, envs, core::Rng{1});
  std::vector<long> saved_during_callback;
  ppo.train(3 * 128, [&](const rl::IterationStats&) {
    saved_during_callback.push_back(
        std::filesystem::exists(config.checkpoint)
            ? core::CheckpointReader(config.checkpoint).read_int("trainer/iteration")
            : 0);
  });
  REQUIRE(saved_during_callback == std::vector<long>{0, 1, 2});
  REQUIRE(core::CheckpointReader(config.checkpoint).read_int("trainer/iteration") == 3);
  std::filesystem::remove_all(dir);
}

TEST_CASE("an interrupted and resumed run ends with exactly the uninterrupted parameters",
          "[trainer][resume]") {
  const auto dir = temp_dir("resume");
  const rl::PpoConfig config = small_config();
  const long total = 6 * 128;
  auto parameters_of = [](rl::Ppo<env::Pendulum>& ppo) {
    std::vector<Matrix<float>> values;
    ppo.actor().visit_params([&](auto& p) { values.push_back(p.value); });
    ppo.critic().visit_params([&](auto& p) { values.push_back(p.value); });
    values.push_back(ppo.log_std().of(0).value);
    return values;
  };

  env::VecEnv<env::Pendulum> envs_a(config.num_envs, 3, 1);
  rl::Ppo<env::Pendulum> uninterrupted(config, envs_a, core::Rng{1});
  uninterrupted.train(total);

  const auto checkpoint = dir / "run.ckpt";
  {
    env::VecEnv<env::Pendulum> envs_b(config.num_envs, 3, 1);
    rl::Ppo<env::Pendulum> first_half(config, envs_b, core::Rng{1});
    first_half.train(total, [&](const rl::IterationStats& stats) {
      if (stats.iteration == 3) {
        first_half.save_checkpoint(checkpoint);
        first_half.request_stop();
      }
    });
    REQUIRE(first_half.iteration() == 3);
  }
  env::VecEnv<env::Pendulum> envs_c(config.num_envs, 99, 2);  // other seed and threads: restored
  rl::Ppo<env::Pendulum> resumed(config, envs_c, core::Rng{12345});
  resumed.load_checkpoint(checkpoint);
  resumed.train(total);
  REQUIRE(resumed.iteration() == 6);
  REQUIRE(parameters_of(resumed) == parameters_of(uninterrupted));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a resumed run reports the uninterrupted run's mean episode return",
          "[trainer][resume]") {
  const auto dir = temp_dir("resume_returns");
  rl::PpoConfig config = small_config();
  config.num_envs = 2;
  config.rollout_steps = 128;  // Pendulum episodes (200 steps) end during iteration 2
  config.minibatches = 2;
  const long total = 4 * config.samples_per_iteration();
  env::VecEnv<env::Pendulum> envs_a(config.num_envs, 5, 1);
  rl::Ppo<env::Pendulum> uninterrupted(config, envs_a, core::Rng{2});
  std::vector<double> expected;
  uninterrupted.train(
      total, [&](const rl::IterationStats& s) { expected.push_back(s.mean_episode_return); });

  const auto checkpoint = dir / "run.ckpt";
  {
    env::VecEnv<env::Pendulum> envs_b(config.num_envs, 5, 1);
    rl::Ppo<env::Pendulum> first_half(config, envs_b, core::Rng{2});
    first_half.train(total, [&](const rl::IterationStats& stats) {
      if (stats.iteration == 2) {
        first_half.save_checkpoint(checkpoint);
        first_half.request_stop();
      }
    });
  }
  env::VecEnv<env::Pendulum> envs_c(config.num_envs, 5, 1);
  rl::Ppo<env::Pendulum> resumed(config, envs_c, core::Rng{2});
  resumed.load_checkpoint(checkpoint);
  // Before training on, last_stats() already reports the checkpoint's iteration and return.
  CHECK(resumed.last_stats().iteration == 2);
  CHECK(resumed.last_stats().env_steps == 2 * config.samples_per_iteration());
  CHECK(resumed.last_stats().mean_episode_return == expected[1]);
  std::vector<double> after_resume;
  resumed.train(
      total, [&](const rl::IterationStats& s) { after_resume.push_back(s.mean_episode_return); });
  REQUIRE(expected.size() == 4);
  REQUIRE(after_resume.size() == 2);
  REQUIRE(std::isfinite(expected[1]));
  CHECK(after_resume[0] == expected[2]);
  CHECK(after_resume[1] == expected[3]);
  std::filesystem::remove_all(dir);
}

// Snapshots of the Bullet environments (env::SnapshotEnv): save mid-episode, go on, load into
// another instance with another history, go on with the same actions => bitwise the same.
// And the trainer built on them: an interrupted and resumed PPO run on the quadrotor equals the
// uninterrupted one.

#include <catch2/catch.hpp>
#include <nasrl/core/checkpoint.hpp>
#include <nasrl/core/rng.hpp>
#include <nasrl/env/bullet/quadrotor.hpp>
#include <nasrl/env/bullet/quadrotor_controller.hpp>
#include <nasrl/env/bullet/walker.hpp>
#include <nasrl/env/vec_env.hpp>
#include <nasrl/rl/ppo.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "../support/corrupt_records.hpp"
#include "../support/test_config.hpp"

using namespace nasrl;
using env::bullet::Quadrotor;
using env::bullet::QuadrotorConfig;
using env::bullet::Walker;
using env::bullet::WalkerConfig;

namespace {

std::filesystem::path temp_file(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "nasrl_env_snapshots";
  std::filesystem::create_directories(dir);
  return dir / name;
}

template <class E>
typename E::Action random_action(core::Rng& rng) {
  typename E::Action a;
  for (int i = 0; i < E::act_dim; ++i) a[i] = rng.uniform(-1.0, 1.0);
  return a;
}

void append_walker(std::vector<double>& trace, const env::Step<14, env::bullet::WalkerInfo>& s) {
  trace.insert(trace.end(), s.observation.begin(), s.observation.end());
  trace.push_back(s.reward);
  trace.push_back(s.terminated ? 1.0 : 0.0);
  trace.push_back(s.truncated ? 1.0 : 0.0);
  trace.push_back(s.info.x_distance);
  trace.insert(trace.end(), s.info.joint_torques.begin(), s.info.joint_torques.end());
}

void append_quad(std::vector<double>& trace, const env::Step<18, env::bullet::QuadrotorInfo>& s) {
  trace.insert(trace.end(), s.observation.begin(), s.observation.end());
  trace.push_back(s.reward);
  trace.push_back(s.terminated ? 1.0 : 0.0);
  trace.push_back(s.truncated ? 1.0 : 0.0);
  trace.push_back(s.info.distance_to_goal);
  trace.push_back(s.info.mean_distance_to_goal);
  trace.push_back(s.info.on_floor ? 1.0 : 0.0);
  trace.push_back(s.info.crashed ? 1.0 : 0.0);
}

// Steps `steps` times with actions drawn from `rng`; stops at the end of the episode.
template <class E, class Append>
std::vector<double> continue_episode(E& env, core::Rng rng, int steps, Append append) {
  std::vector<double> trace;
  for (int t = 0; t < steps; ++t) {
    const auto step = env.step(random_action<E>(rng));
    append(trace, step);
    if (step.terminated || step.truncated) break;
  }
  return trace;
}

}  // namespace

TEST_CASE("walker snapshot: save mid-episode, load elsewhere, the continuation is bitwise equal",
          "[walker][snapshot]") {
  const auto path = temp_file("walker.ckpt");
  Walker original{WalkerConfig{}};  // rough terrain and the random push
  original.reset(5);
  core::Rng rng{8};
  for (int t = 0; t < 60; ++t) REQUIRE_FALSE(original.step(random_action<Walker>(rng)).terminated);
  core::CheckpointWriter writer;
  original.save_state(writer, "walker");
  writer.write(path);
  const auto expected = continue_episode(original, core::Rng{9}, 80, append_walker);
  REQUIRE(expected.size() > 14 * 20);

  Walker restored{WalkerConfig{}};
  restored.reset(77);  // another episode in its world first
  for (int t = 0; t < 10; ++t) restored.step(random_action<Walker>(rng));
  restored.load_state(core::CheckpointReader(path), "walker");
  REQUIRE(restored.elapsed_steps() == 60);
  REQUIRE(restored.terrain().heights == [] {
    Walker fresh{WalkerConfig{}};
    fresh.reset(5);
    return fresh.terrain().heights;
  }());
  REQUIRE(continue_episode(restored, core::Rng{9}, 80, append_walker) == expected);

  // A walker that never started loads as one that never started.
  Walker unstarted{WalkerConfig{}};
  core::CheckpointWriter empty_writer;
  unstarted.save_state(empty_writer, "walker");
  empty_writer.write(path);
  restored.load_state(core::CheckpointReader(path), "walker");
  REQUIRE_THROWS_AS(restored.step(Walker::Action::Zero()), nasrl::Error);
  std::filesystem::remove(path);
}

TEST_CASE("walker snapshot: another config or a replay that goes elsewhere is refused",
          "[walker][snapshot]") {
  const auto path = temp_file("walker_refused.ckpt");
  Walker walker{WalkerConfig{}};
  walker.reset(3);
  core::Rng rng{4};
  std::vector<Walker::Action> actions;
  for (int t = 0; t < 20; ++t) {
    actions.push_back(random_action<Walker>(rng));
    walker.step(actions.back());
  }
  core::CheckpointWriter writer;
  walker.save_state(writer, "walker");
  writer.write(path);
  WalkerConfig other;
  other.physics_substeps = 3;
  Walker different{other};
  REQUIRE_THROWS_WITH(
      different.load_state(core::CheckpointReader(path), "walker"),
      Catch::Contains("saved with WalkerConfig physics_substeps = 2, this one has 3"));

  // The same records with another seed: the replay cannot reach the saved digest.
  const core::CheckpointReader saved(path);
  Eigen::VectorXd config(saved.record("walker/config").rows);
  saved.read_matrix("walker/config", config);
  Eigen::VectorXd digest(saved.record("walker/digest").rows);
  saved.read_matrix("walker/digest", digest);
  Eigen::Matrix<double, 4, Eigen::Dynamic> recorded(4, 20);
  for (int t = 0; t < 20; ++t) recorded.col(t) = actions[std::size_t(t)];
  core::CheckpointWriter forged;
  forged.add_matrix("walker/config", config);
  forged.add_int("walker/started", 1);
  forged.add_int("walker/seed", 4);
  forged.add_int("walker/steps", 20);
  forged.add_matrix("walker/actions", recorded);
  forged.add_matrix("walker/digest", digest);
  const auto forged_path = temp_file("walker_forged.ckpt");
  forged.write(forged_path);
  Walker victim{WalkerConfig{}};
  REQUIRE_THROWS_WITH(victim.load_state(core::CheckpointReader(forged_path), "walker"),
                      Catch::Contains("did not reproduce the saved state"));
  std::filesystem::remove(path);
  std::filesystem::remove(forged_path);
}

TEST_CASE("quadrotor snapshot: flight and floor contact continue bitwise after a load",
          "[quadrotor][snapshot]") {
  const auto path = temp_file("quad.ckpt");
  QuadrotorConfig config;  // the four-scenario mixture, OU thrust noise
  config.sensor_noise.position = 0.01;
  config.sensor_noise.angular_velocity = 0.05;
  for (const bool on_floor : {false, true}) {
    INFO("saved " << (on_floor ? "resting on the floor" : "in flight"));
    Quadrotor original{config};
    Quadrotor::Observation obs = original.reset(21);
    const env::bullet::HoverController controller(config.dynamics);
    core::Rng rng{2};
    bool touching = false;
    for (int t = 0; t < 150; ++t) {
      // Motors off drop it onto the floor (a contact manifold with warm-start impulses); in
      // flight the scripted controller follows the goal, with some noise on its actions.
      const Quadrotor::Action a =
          on_floor
              ? Quadrotor::Action(Quadrotor::Action::Constant(-1.0))
              : Quadrotor::Action(controller.action(obs) + 0.05 * random_action<Quadrotor>(rng));
      const auto step = original.step(a);
      obs = step.observation;
      touching = step.info.on_floor;
    }
    REQUIRE(touching == on_floor);
    core::CheckpointWriter writer;
    original.save_state(writer, "quad");
    writer.write(path);
    const auto expected = continue_episode(original, core::Rng{3}, 200, append_quad);

    Quadrotor restored{config};
    restored.reset(5);
    for (int t = 0; t < 30; ++t) restored.step(random_action<Quadrotor>(rng));
    restored.load_state(core::CheckpointReader(path), "quad");
    REQUIRE(restored.time() == 150 * Quadrotor::control_dt);
    REQUIRE(continue_episode(restored, core::Rng{3}, 200, append_quad) == expected);
  }
  std::filesystem::remove(path);
}

TEST_CASE("quadrotor snapshot: episodes changed by set_state or set_goal are refused",
          "[quadrotor][snapshot]") {
  Quadrotor quad{QuadrotorConfig{}};
  core::CheckpointWriter writer;
  quad.set_goal(Eigen::Vector3d(0, 0, 2));
  REQUIRE_THROWS_WITH(quad.save_state(writer, "quad"), Catch::Contains("set_goal"));
  quad.reset(1);
  quad.save_state(writer, "quad");  // a new episode is replayable again
  QuadrotorConfig other;
  other.episode_seconds = 2.0;
  const auto path = temp_file("quad_other.ckpt");
  writer.write(path);
  Quadrotor different{other};
  REQUIRE_THROWS_WITH(different.load_state(core::CheckpointReader(path), "quad"),
                      Catch::Contains("QuadrotorConfig episode_seconds = 15, this one has 2"));
  std::filesystem::remove(path);
}

TEST_CASE("quadrotor snapshot: every config field is in the fingerprint, nested ones by name",
          "[quadrotor][snapshot]") {
  // Fields the hand-counted fingerprint had missed, and the randomisation's.
  Quadrotor quad{QuadrotorConfig{}};
  core::CheckpointWriter writer;
  quad.save_state(writer, "quad");
  const auto path = temp_file("quad_fields.ckpt");
  writer.write(path);
  const auto refused = [&](const QuadrotorConfig& other, const std::string& field) {
    Quadrotor different{other};
    REQUIRE_THROWS_WITH(different.load_state(core::CheckpointReader(path), "quad"),
                        Catch::Contains("QuadrotorConfig " + field));
  };
  QuadrotorConfig arms;
  arms.dynamics.motor_positions[2].x() *= 1.01;
  refused(arms, "dynamics.motor_positions[2][0]");
  QuadrotorConfig spin;
  spin.dynamics.spin = {1.0, -1.0, 1.0, -1.0};
  refused(spin, "dynamics.spin[0]");
  QuadrotorConfig randomized;
  randomized.randomize.enabled = true;
  refused(randomized, "randomize.enabled = 0, this one has 1");
  QuadrotorConfig latency;
  latency.randomize.max_action_latency = 2;
  refused(latency, "randomize.max_action_latency");
  QuadrotorConfig bias;
  bias.sensor_noise.angular_velocity_bias.z() = 0.01;
  refused(bias, "sensor_noise.angular_velocity_bias[2]");
  std::filesystem::remove(path);
}

TEST_CASE("VecEnv save/load continues quadrotors and walkers bitwise, auto-resets included",
          "[quadrotor][walker][vec_env][snapshot]") {
  const auto path = temp_file("vec.ckpt");
  const auto run = [&]<class E>(env::VecEnv<E>& envs, core::Rng& rng, int steps, int& ended) {
    std::vector<double> trace;
    Eigen::Matrix<double, E::act_dim, Eigen::Dynamic> actions(E::act_dim, envs.size());
    for (int t = 0; t < steps; ++t) {
      for (Eigen::Index i = 0; i < actions.size(); ++i) actions.data()[i] = rng.uniform(-1, 1);
      envs.step(actions);
      trace.insert(trace.end(), envs.observations().data(),
                   envs.observations().data() + envs.observations().size());
      trace.insert(trace.end(), envs.rewards().begin(), envs.rewards().end());
      for (Eigen::Index i = 0; i < envs.size(); ++i) {
        ended += envs.terminated()[std::size_t(i)] + envs.truncated()[std::size_t(i)];
        trace.push_back(envs.terminated()[std::size_t(i)] + 2.0 * envs.truncated()[std::size_t(i)]);
      }
      for (const auto& record : envs.take_finished_episodes()) {
        trace.push_back(record.episode_return);
        trace.push_back(record.length);
      }
    }
    return trace;
  };
  const auto check = [&]<class E>(const typename E::Config& config, int before, int after) {
    env::VecEnv<E> original(6, 11, 1, config);
    original.reset();
    core::Rng rng{5};
    int ended = 0;
    run(original, rng, before, ended);
    core::CheckpointWriter writer;
    original.save(writer, "envs");
    writer.write(path);
    core::Rng continuation = rng;
    int ended_after = 0;
    const auto expected = run(original, rng, after, ended_after);
    REQUIRE(ended + ended_after > 0);

    env::VecEnv<E> restored(6, 999, 2, config);  // other seed and threads: all restored
    restored.reset();
    restored.load(core::CheckpointReader(path), "envs");
    int ended_restored = 0;
    REQUIRE(run(restored, continuation, after, ended_restored) == expected);
    REQUIRE(ended_restored == ended_after);
  };
  QuadrotorConfig quad;
  quad.episode_seconds = 0.6;  // episodes end inside the compared stretch
  check.operator()<Quadrotor>(quad, 100, 100);
  WalkerConfig walker;
  walker.max_episode_steps = 100;
  check.operator()<Walker>(walker, 60, 150);
  std::filesystem::remove(path);
}

TEST_CASE("a refused VecEnv load leaves every environment as it was, replays included",
          "[quadrotor][walker][vec_env][snapshot]") {
  const auto check = [&]<class E>(const typename E::Config& config) {
    auto stepped = [&](env::VecEnv<E>& envs, std::uint64_t seed, int steps) {
      envs.reset();
      core::Rng rng{seed};
      Eigen::Matrix<double, E::act_dim, Eigen::Dynamic> actions(E::act_dim, envs.size());
      for (int t = 0; t < steps; ++t) {
        for (Eigen::Index i = 0; i < actions.size(); ++i) actions.data()[i] = rng.uniform(-1, 1);
        envs.step(actions);
      }
    };
    auto image_of = [](const env::VecEnv<E>& envs) {
      core::CheckpointWriter writer;
      envs.save(writer, "envs");
      return writer.image();
    };
    env::VecEnv<E> source(3, 11, 1, config), target(3, 12, 1, config);
    stepped(source, 1, 40);
    stepped(target, 2, 25);
    const auto good = image_of(source);
    const auto load = [&](const core::CheckpointReader& reader) { target.load(reader, "envs"); };
    const int refused = nasrl_test::check_refused_loads_change_nothing(
        good, [&] { return image_of(target); }, load);
    REQUIRE(refused ==
            3 * static_cast<int>(core::CheckpointReader(good, "good").record_names().size()));

    // The last environment's saved state does not match its replay: the first two have been
    // replayed by then, and must be put back.
    const core::CheckpointReader reader(good, "good");
    core::CheckpointWriter tampered;
    for (const auto& name : reader.record_names()) {
      auto record = reader.record(name);
      std::vector<unsigned char> data(record.data.begin(), record.data.end());
      if (name == "envs/2/env/digest") data[0] ^= 1;
      tampered.add_raw(name, record.type, record.rows, record.cols, data);
    }
    const auto before = image_of(target);
    REQUIRE_THROWS_WITH(load(core::CheckpointReader(tampered.image(), "tampered")),
                        Catch::Contains("envs/2/env"));
    REQUIRE(image_of(target) == before);
    load(reader);
    REQUIRE(image_of(target) == good);
  };
  check.operator()<Quadrotor>(QuadrotorConfig{});
  check.operator()<Walker>(WalkerConfig{});
}

TEST_CASE("an interrupted and resumed PPO run on the quadrotor equals the uninterrupted one",
          "[quadrotor][snapshot][resume]") {
  const auto path = temp_file("ppo_quad.ckpt");
  rl::PpoConfig config = test_config(4, 16, 2);
  config.policy_hidden = {8};
  QuadrotorConfig quad;
  quad.episode_seconds = 0.5;  // resets inside the run, and mid-episode envs at the checkpoint
  const long total = 6 * 64;
  const auto parameters_of = [](rl::Ppo<Quadrotor>& ppo) {
    std::vector<Matrix<float>> values;
    ppo.actor().visit_params([&](auto& p) { values.push_back(p.value); });
    ppo.critic().visit_params([&](auto& p) { values.push_back(p.value); });
    values.push_back(ppo.log_std().of(0).value);
    return values;
  };

  env::VecEnv<Quadrotor> envs_a(config.num_envs, 3, 1, quad);
  rl::Ppo<Quadrotor> uninterrupted(config, envs_a, core::Rng{1});
  uninterrupted.train(total);
  {
    env::VecEnv<Quadrotor> envs_b(config.num_envs, 3, 1, quad);
    rl::Ppo<Quadrotor> first_half(config, envs_b, core::Rng{1});
    first_half.train(total, [&](const rl::IterationStats& stats) {
      if (stats.iteration == 3) {
        first_half.save_checkpoint(path);
        first_half.request_stop();
      }
    });
    REQUIRE(first_half.iteration() == 3);
  }
  env::VecEnv<Quadrotor> envs_c(config.num_envs, 99, 1, quad);
  rl::Ppo<Quadrotor> resumed(config, envs_c, core::Rng{12345});
  resumed.load_checkpoint(path);
  resumed.train(total);
  REQUIRE(resumed.iteration() == 6);
  REQUIRE(resumed.env_steps() == uninterrupted.env_steps());
  REQUIRE(parameters_of(resumed) == parameters_of(uninterrupted));
  std::filesystem::remove(path);
}

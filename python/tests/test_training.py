import os
import signal

import numpy as np
import pytest

import nasrl


def small_config(**changes):
    fields = dict(num_envs=16, rollout_steps=32, env_threads=2, epochs=2, minibatches=2,
                  learning_rate=1e-3, gamma=0.95, meta_batch=4, progress=False)
    fields.update(changes)
    return nasrl.PpoConfig(**fields)


def space():
    return nasrl.SearchSpace.mlp([4, 8, 16], max_depth=2)


def test_ppo_pendulum_equals_the_cpp_run_bitwise(reference, tmp_path):
    config = small_config()
    config.save(tmp_path / "config.json")
    cpp_return = float(reference("ppo", tmp_path / "config.json", 8192, 1, 7, tmp_path / "cpp.ckpt"))
    run = nasrl.Ppo(config, env="pendulum", seed=7, env_seed=1).train(8192)
    run.save(tmp_path / "python.ckpt")
    assert np.isfinite(cpp_return) and run.last_stats["mean_episode_return"] == cpp_return
    assert (tmp_path / "python.ckpt").read_bytes() == (tmp_path / "cpp.ckpt").read_bytes()


def test_hyperppo_pendulum_equals_the_cpp_run_bitwise(reference, tmp_path):
    config = small_config()
    config.save(tmp_path / "config.json")
    cpp_return = float(reference("hyperppo", tmp_path / "config.json", 8192, 1, 42,
                                 tmp_path / "cpp.ckpt", "4,8,16", 2))
    run = nasrl.HyperPpo(space(), config, env="pendulum", seed=42, env_seed=1).train(8192)
    run.save(tmp_path / "python.ckpt")
    assert np.isfinite(cpp_return) and run.last_stats["mean_episode_return"] == cpp_return
    assert (tmp_path / "python.ckpt").read_bytes() == (tmp_path / "cpp.ckpt").read_bytes()


def test_the_callback_gets_every_iteration_and_false_stops():
    seen = []
    run = nasrl.Ppo(small_config())
    run.train(512 * 5, lambda stats: seen.append(stats) or len(seen) < 2)
    assert [s["iteration"] for s in seen] == [1, 2] and run.iteration == 2
    assert seen[1]["env_steps"] == 1024 and np.isfinite(seen[1]["value_loss"])


def test_ctrl_c_stops_between_iterations_and_the_run_continues():
    run = nasrl.Ppo(small_config())

    def interrupt(stats):
        if stats["iteration"] == 2:
            os.kill(os.getpid(), signal.SIGINT)

    with pytest.raises(KeyboardInterrupt):
        run.train(512 * 5, interrupt)
    assert run.iteration == 2
    run.train(512 * 5)
    assert run.iteration == 5


def test_an_exception_in_the_callback_stops_training_and_is_raised():
    run = nasrl.HyperPpo(space(), small_config())

    def fail(stats):
        raise RuntimeError(f"stop at {stats['iteration']}")

    with pytest.raises(RuntimeError, match="stop at 1"):
        run.train(512 * 3, fail)
    assert run.iteration == 1


def test_a_loaded_checkpoint_resumes_bitwise_and_a_refused_one_changes_nothing(tmp_path):
    run = nasrl.HyperPpo(space(), small_config()).train(1024)
    run.save(tmp_path / "half.ckpt")
    run.train(2048).save(tmp_path / "straight.ckpt")
    resumed = nasrl.HyperPpo(space(), small_config())
    resumed.load(tmp_path / "half.ckpt")
    assert resumed.iteration == 2
    resumed.train(2048).save(tmp_path / "resumed.ckpt")
    assert (tmp_path / "resumed.ckpt").read_bytes() == (tmp_path / "straight.ckpt").read_bytes()

    other = nasrl.Ppo(small_config())
    other.save(tmp_path / "before.ckpt")
    with pytest.raises(nasrl.Error, match="checkpoint"):
        other.load(tmp_path / "half.ckpt")
    other.save(tmp_path / "after.ckpt")
    assert (tmp_path / "after.ckpt").read_bytes() == (tmp_path / "before.ckpt").read_bytes()


def test_estimated_policies_run_on_numpy_observations():
    run = nasrl.HyperPpo(space(), small_config()).train(512)
    policy = run.ghn.estimate("8-4")
    assert policy.hidden_widths == [8, 4] and (policy.obs_dim, policy.act_dim) == (3, 1)
    assert policy.num_params == nasrl.Architecture.parse("8-4").num_params(3, 1)
    batch = np.random.default_rng(0).normal(size=(5, 3))
    actions = policy(batch)
    assert actions.shape == (5, 1) and actions.dtype == np.float64
    assert np.array_equal(policy(batch[2]), actions[2])
    assert np.array_equal(policy.obs_norm.mean, run.obs_norm.mean)
    with pytest.raises(nasrl.Error, match=r"Policy: array of shape \(5, 4\), expected \(3,\) or \(n, 3\)"):
        policy(np.zeros((5, 4)))
    assert run.ghn.estimate(nasrl.Architecture([16])).hidden_widths == [16]


def test_a_search_space_deeper_than_the_critic_encodes_is_refused():
    with pytest.raises(nasrl.Error, match="raise HyperPpo's MaxDepth"):
        nasrl.HyperPpo(nasrl.SearchSpace.mlp([4], max_depth=5), small_config())


def test_ppo_learns_pendulum_as_the_cpp_learning_test_with_its_seed(reference, tmp_path):
    # tests/rl_learning/test_ppo_pendulum.cpp's config and seeds (trainer 7, envs 1): the same
    # weights as the C++ run, and the same bar on 10 fresh deterministic episodes.
    config = nasrl.PpoConfig(num_envs=16, rollout_steps=128, env_threads=1, epochs=10,
                             minibatches=4, learning_rate=1e-3, lr_schedule="linear", gamma=0.95,
                             gae_lambda=0.95, value_clip=0.0, policy_hidden=[64, 64],
                             progress=False)
    config.save(tmp_path / "config.json")
    reference("ppo", tmp_path / "config.json", 300_000, 1, 7, tmp_path / "cpp.ckpt")
    run = nasrl.Ppo(config, env="pendulum", seed=7, env_seed=1).train(300_000)
    run.save(tmp_path / "python.ckpt")
    assert (tmp_path / "python.ckpt").read_bytes() == (tmp_path / "cpp.ckpt").read_bytes()
    policy, env, total = run.policy, nasrl.envs.Pendulum(), 0.0
    for episode in range(10):
        obs, _ = env.reset(seed=1000 + episode)
        while True:
            obs, reward, terminated, truncated, _ = env.step(policy(obs))
            total += reward
            if terminated or truncated:
                break
    assert total / 10 > -400


def test_training_releases_the_gil():
    # Python code runs beside train(): with the GIL held through the C++ loop, the counter below
    # could not move until training ended.
    import threading

    run = nasrl.Ppo(small_config())
    worker = threading.Thread(target=run.train, args=(512 * 6,))
    count = 0
    worker.start()
    while worker.is_alive():
        count += 1
    worker.join()
    assert run.iteration == 6 and count > 1000

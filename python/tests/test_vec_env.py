import numpy as np
import pytest

import nasrl
from conftest import bullet


def test_step_returns_batched_copies_with_gymnasium_dtypes():
    envs = nasrl.envs.VecEnv("pendulum", 8, seed=1, threads=2)
    obs, info = envs.reset()
    assert obs.shape == (8, 3) and obs.dtype == np.float64 and info == {}
    assert envs.observation_space.shape == (8, 3) and envs.single_action_space.shape == (1,)
    before = obs.copy()
    obs, rewards, terminated, truncated, infos = envs.step(np.zeros((8, 1)))
    assert rewards.shape == (8,) and rewards.dtype == np.float64
    assert terminated.dtype == np.bool_ and truncated.shape == (8,)
    assert "final_obs" not in infos and "_episode" not in infos  # no episode ended
    envs.step(np.zeros((8, 1)))
    assert np.array_equal(before, envs.reset(seed=1)[0])  # copies: a later step changed nothing
    assert not np.shares_memory(obs, envs.step(np.zeros((8, 1)))[0])


def test_ended_episodes_reset_in_the_same_step():
    envs = nasrl.envs.VecEnv("pendulum", 4, seed=2, threads=1, max_episode_steps=5)
    assert envs.metadata["autoreset_mode"] is nasrl.envs.AutoresetMode.SAME_STEP
    envs.reset()
    total = np.zeros(4)
    for _ in range(4):
        obs, rewards, terminated, truncated, infos = envs.step(np.full((4, 1), 0.3))
        total += rewards
        assert not truncated.any() and "final_obs" not in infos and "episode" not in infos
    last_obs = obs
    obs, rewards, terminated, truncated, infos = envs.step(np.full((4, 1), 0.3))
    total += rewards
    assert truncated.all() and not terminated.any() and infos["_final_obs"].all()
    assert infos["final_obs"].shape == (4, 3) and infos["_final_obs"].dtype == np.bool_
    assert infos["_episode"].all()
    assert np.array_equal(infos["episode"]["r"], total) and np.all(infos["episode"]["l"] == 5)
    # The final observation follows the last one; the returned one starts a new episode.
    assert not np.array_equal(obs, infos["final_obs"])
    assert np.abs(infos["final_obs"][:, 2] - last_obs[:, 2]).max() < 2.0


def test_results_do_not_depend_on_threads_or_the_action_dtype():
    runs = []
    for threads, dtype in [(1, np.float64), (2, np.float64), (2, np.float32)]:
        envs = nasrl.envs.VecEnv("pendulum", 16, seed=3, threads=threads)
        envs.reset()
        rng = np.random.default_rng(0)
        for _ in range(30):
            obs = envs.step(rng.uniform(-1, 1, (16, 1)).astype(np.float32).astype(dtype))[0]
        runs.append(obs)
    assert np.array_equal(runs[0], runs[1]) and np.array_equal(runs[1], runs[2])


def test_a_reset_seed_restarts_every_stream():
    envs = nasrl.envs.VecEnv("pendulum", 3, seed=4, threads=1)
    first = envs.reset()[0]
    assert not np.array_equal(first, envs.reset(seed=5)[0])
    assert np.array_equal(first, envs.reset(seed=4)[0])
    assert np.array_equal(first, nasrl.envs.VecEnv("pendulum", 3, seed=4, threads=2).reset()[0])


def test_bad_actions_are_refused_naming_the_problem():
    envs = nasrl.envs.VecEnv("pendulum", 4, seed=1, threads=1)
    with pytest.raises(nasrl.Error, match="call reset"):
        envs.step(np.zeros((4, 1)))
    envs.reset()
    with pytest.raises(nasrl.Error, match=r"expected shape \(4, 1\)"):
        envs.step(np.zeros((4, 2)))
    with pytest.raises(nasrl.Error, match=r"expected shape \(4, 1\)"):
        envs.step(np.zeros(4))
    actions = np.zeros((4, 1))
    actions[2, 0] = np.inf
    with pytest.raises(nasrl.Error, match=r"env 2 action\[0\] = inf"):
        envs.step(actions)
    with pytest.raises(nasrl.Error, match="VecEnv: n = 0 environments"):
        nasrl.envs.VecEnv("pendulum", 0, seed=1, threads=1)


@bullet
def test_quadrotor_infos_are_arrays_per_field():
    envs = nasrl.envs.VecEnv("quadrotor", 6, seed=1, threads=2, scenario="static_goal")
    envs.reset()
    infos = envs.step(np.zeros((6, 4)))[4]
    assert infos["distance_to_goal"].shape == (6,) and infos["crashed"].dtype == np.bool_
    assert infos["scenario"].dtype.kind == "i"
    walkers = nasrl.envs.VecEnv("walker", 3, seed=1, threads=1)
    walkers.reset()
    assert walkers.step(np.zeros((3, 4)))[4]["joint_torques"].shape == (3, 4)

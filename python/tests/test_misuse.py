"""Misuse is refused with nasrl.Error rather than racing or exhausting memory: two Python threads
on one run or VecEnv (their calls release the GIL), configs JSON cannot hold, search spaces too
large to enumerate."""

import threading
import time

import numpy as np
import pytest

import nasrl


def test_a_run_refuses_a_second_thread_while_one_trains_and_its_callback_calls_pass(tmp_path):
    config = nasrl.PpoConfig(num_envs=16, rollout_steps=32, env_threads=1, epochs=1,
                             minibatches=2, progress=False)
    run = nasrl.Ppo(config, seed=1)
    inside, tried = threading.Event(), threading.Event()
    raised = []

    def callback(stats):
        if stats["iteration"] == 1:  # the training thread's own calls pass
            run.save(tmp_path / "inside.ckpt")
            assert run.evaluate(episodes=1, num_envs=2).episodes == 1
            assert run.iteration == 1 and run.policy.obs_dim == 3
            inside.set()
        return not tried.is_set()  # trains on, the GIL mostly released, until the check is done

    def train():
        try:
            run.train(10**15, callback)  # until the callback stops it
        except BaseException as error:  # reported by the main thread
            raised.append(error)

    trainer = threading.Thread(target=train)
    trainer.start()
    try:
        assert inside.wait(60)
        with pytest.raises(nasrl.Error) as error:
            run.save(tmp_path / "outside.ckpt")
        assert str(error.value) == (
            "Ppo('Pendulum').save: refused, another Python thread is in train() of this object "
            "(its calls release the GIL); give each thread its own object or serialise the calls "
            "with a lock")
        for call in (lambda: run.train(512), lambda: run.env_steps, lambda: run.policy,
                     lambda: run.evaluate(episodes=1, num_envs=2)):
            with pytest.raises(nasrl.Error, match=r"is in train\(\) of this object"):
                call()
    finally:
        tried.set()
        trainer.join(60)
    assert not trainer.is_alive() and raised == []
    assert (tmp_path / "inside.ckpt").exists() and not (tmp_path / "outside.ckpt").exists()
    # The refused calls changed nothing: the run goes on from this thread (one iteration: its
    # target is still the 10^15 steps of the stopped train call).
    iterations = run.iteration
    run.train(512, lambda stats: False)
    assert run.iteration == iterations + 1
    run.save(tmp_path / "after.ckpt")


def test_a_hyperppo_run_refuses_a_second_thread_while_one_trains():
    config = nasrl.PpoConfig(num_envs=16, rollout_steps=32, env_threads=1, epochs=1,
                             minibatches=2, meta_batch=2, progress=False)
    run = nasrl.HyperPpo(nasrl.SearchSpace.mlp([4, 8], max_depth=2), config, seed=1)
    inside, tried = threading.Event(), threading.Event()

    def callback(stats):
        run.ghn.estimate("4")  # the training thread's own call
        inside.set()
        return not tried.is_set()

    trainer = threading.Thread(target=run.train, args=(10**15, callback))
    trainer.start()
    try:
        assert inside.wait(60)
        with pytest.raises(nasrl.Error, match=r"HyperPpo\('Pendulum'\)\.estimate: refused"):
            run.ghn.estimate("8")
        with pytest.raises(nasrl.Error, match=r"HyperPpo\('Pendulum'\)\.evaluate_all: refused"):
            run.evaluate_all(episodes=1, num_envs=2, env_seed=5)  # env_seed: no config read
    finally:
        tried.set()
        trainer.join(60)
    assert not trainer.is_alive()


def test_a_vec_env_refuses_a_second_thread_while_one_steps():
    # 200 000 envs: a step takes milliseconds without the GIL, so the other thread, which gets
    # the GIL as soon as the step releases it, calls step while the first one runs.
    envs = nasrl.envs.VecEnv("pendulum", 200_000, seed=1, threads=1)
    envs.reset()
    actions = np.zeros((envs.num_envs, 1))
    refused, done = [], threading.Event()

    def hammer():
        deadline = time.monotonic() + 60
        while not done.is_set() and time.monotonic() < deadline:
            try:
                envs.step(actions)
            except nasrl.Error as error:
                refused.append(str(error))
                done.set()

    threads = [threading.Thread(target=hammer) for _ in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert refused, "no call was refused in 60 s"
    assert refused[0].startswith("VecEnv('Pendulum').step: refused, another Python thread is in "
                                 "step() of this object")
    envs.step(actions)  # and the VecEnv steps on


def test_objects_of_their_own_run_in_threads_at_once():
    errors = []

    def steps(seed):
        try:
            envs = nasrl.envs.VecEnv("pendulum", 20_000, seed=seed, threads=1)
            envs.reset()
            for _ in range(20):
                envs.step(np.zeros((envs.num_envs, 1)))
        except nasrl.Error as error:
            errors.append(error)

    threads = [threading.Thread(target=steps, args=(seed,)) for seed in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert errors == []


def test_values_json_cannot_hold_are_refused_naming_their_key():
    with pytest.raises(nasrl.Error) as error:
        nasrl.PpoConfig(learning_rate=float("nan"))
    assert str(error.value) == (
        "PpoConfig: key 'learning_rate' has value nan, which JSON cannot hold (Out of range float "
        "values are not JSON compliant), expected a finite number, a string, a bool or a list of "
        "them")
    config = nasrl.PpoConfig()
    with pytest.raises(nasrl.Error, match="key 'gamma' has value inf, which JSON cannot hold"):
        config.gamma = float("inf")
    with pytest.raises(nasrl.Error, match=r"key 'policy_hidden' has value \[64, nan\]"):
        nasrl.PpoConfig.from_dict({"policy_hidden": [64, float("nan")]})
    with pytest.raises(nasrl.Error, match="key 'epochs' has value <object object at .* is not JSON "
                                          "serializable"):
        nasrl.PpoConfig(epochs=object())
    assert config == nasrl.PpoConfig()  # a refused value changes nothing


def test_search_spaces_that_would_exhaust_memory_are_refused_naming_the_bound():
    with pytest.raises(nasrl.Error) as error:
        nasrl.SearchSpace.mlp(max_depth=16)  # 7 widths: 3.9e13 architectures
    assert str(error.value) == ("SearchSpace::mlp: 7 widths at depths 1..16 give more than 1000000 "
                                "architectures, the bound SearchSpace::max_mlp_size")
    with pytest.raises(nasrl.Error, match=r"architecture 1048576-1048576 has 1099515822081 "
                                          r"parameters .* \(SearchSpace::max_mlp_params\)"):
        nasrl.SearchSpace.mlp([2**20], max_depth=2)
    with pytest.raises(nasrl.Error, match="width 1099511627776 is too large, expected at most "
                                          "1048576"):
        nasrl.SearchSpace.mlp([2**40])
    assert len(nasrl.SearchSpace.mlp([4, 8], max_depth=2)) == 6

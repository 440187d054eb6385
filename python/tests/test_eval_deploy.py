import numpy as np
import pytest

import nasrl
from conftest import bullet


@pytest.fixture(scope="module")
def trained():
    config = nasrl.PpoConfig(num_envs=16, rollout_steps=32, epochs=2, minibatches=2, meta_batch=4,
                             learning_rate=1e-3, gamma=0.95, progress=False)
    return nasrl.HyperPpo(nasrl.SearchSpace.mlp([4, 8, 16], max_depth=2), config).train(1024)


def test_evaluate_all_gives_a_row_per_architecture_in_space_order(trained):
    table = nasrl.eval.evaluate_all(trained, episodes=2, num_envs=16)
    assert [row.arch for row in table] == [str(arch) for arch in trained.space]
    assert [row.params for row in table] == [arch.num_params(3, 1) for arch in trained.space]
    assert all(row.episodes == 2 and np.isfinite(row.mean_return) for row in table)
    again = nasrl.eval.evaluate_all(trained, episodes=2, num_envs=16)
    assert [row.mean_return for row in again] == [row.mean_return for row in table]


def test_selection_curve_and_front_follow_the_table(trained):
    table = nasrl.eval.evaluate_all(trained, episodes=2, num_envs=16)
    picks = nasrl.eval.select_thresholds(table, [90, 50])
    assert picks.max.mean_return == max(row.mean_return for row in table)
    assert picks.at(50).params <= picks.at(90).params and set(picks.picks) == {90, 50}
    curve = nasrl.eval.survival_curve(table, 10)
    assert len(curve) == 10 and curve[0][1] == len(table) and curve[-1][1] >= 1
    front = nasrl.eval.pareto_front(table)
    assert [r.params for r in front] == sorted(r.params for r in front)
    assert all(a.mean_return < b.mean_return for a, b in zip(front, front[1:]))
    with pytest.raises(nasrl.Error, match="percent 120"):
        nasrl.eval.select_thresholds(table, [120])


def test_export_writes_the_header_and_counts_its_bytes(trained, tmp_path):
    policy = trained.ghn.estimate("8")
    report = nasrl.deploy.export_c_header(policy, trained.obs_norm, tmp_path / "p.h", "pendulum_policy")
    text = (tmp_path / "p.h").read_text()
    assert "pendulum_policy_act" in text
    assert report["params"] == policy.num_params == 3 * 8 + 8 + 8 + 1
    assert report["flash_bytes"] == 4 * report["params"] + 4 * 2 * 3
    int8 = nasrl.deploy.export_c_header(policy, trained.obs_norm, tmp_path / "q.h", "q", format="int8")
    assert int8["parameter_bytes"] < report["parameter_bytes"] + 64
    with pytest.raises(nasrl.Error, match="not a C identifier"):
        nasrl.deploy.export_c_header(policy, trained.obs_norm, tmp_path / "x.h", "2fast")
    with pytest.raises(nasrl.Error, match="format 'int4'"):
        nasrl.deploy.export_c_header(policy, trained.obs_norm, tmp_path / "x.h", "x", format="int4")


def test_a_saved_policy_loads_with_the_same_actions(trained, tmp_path):
    policy = trained.ghn.estimate("16-4")
    nasrl.deploy.save_policy(policy, tmp_path / "policy.ckpt")
    loaded = nasrl.deploy.load_policy(tmp_path / "policy.ckpt")
    obs = np.random.default_rng(1).normal(size=(7, 3))
    assert np.array_equal(loaded(obs), policy(obs))


@bullet
def test_quadrotor_rows_carry_the_hover_metrics():
    config = nasrl.PpoConfig(num_envs=4, rollout_steps=16, minibatches=2, policy_hidden=[8],
                             progress=False)
    run = nasrl.Ppo(config, env="quadrotor", env_config={"scenario": "static_goal", "episode_seconds": 1.0})
    row = nasrl.eval.evaluate_policy(run, episodes=2, num_envs=2)
    assert row.arch == "8" and row.episodes == 2
    assert set(row.metrics) == {"distance_last_5s", "crash"}

"""Evaluation and the selection of small architectures (the C++ nasrl::eval)."""

from ._core.eval import (
    ArchitectureResult,
    Selection,
    pareto_front,
    select_thresholds,
    survival_curve,
    write_csv,
)


def evaluate_all(run, episodes=3, num_envs=64, env_seed=None, seed=0, threads=0):
    """Every architecture of a HyperPpo run's search space, evaluated deterministically with the
    GHN's weights on `episodes` episodes each (the same start states for all, from `seed`), on
    num_envs envs seeded env_seed (default: the run's evaluation_envs stream,
    nasrl._core.stream_seed(config.seed, "evaluation_envs"), as the C++ drivers seed theirs). Rows carry the env's metrics
    (quadrotor: distance_last_5s, crash; walker: fall, x_distance)."""
    return run.evaluate_all(episodes, num_envs, env_seed, seed, threads)


def evaluate_policy(run, episodes=10, num_envs=64, env_seed=None, seed=0, threads=0):
    """A Ppo run's policy evaluated as evaluate_all evaluates architectures: one row."""
    return run.evaluate(episodes, num_envs, env_seed, seed, threads)


__all__ = [
    "ArchitectureResult",
    "Selection",
    "evaluate_all",
    "evaluate_policy",
    "pareto_front",
    "select_thresholds",
    "survival_curve",
    "write_csv",
]

"""nasrl from Python: the environments, PPO and HyperPPO, evaluation and export, at C++ speed.

A thin layer over the header-only C++ library (nasrl._core, built with pybind11). Every call that
steps, trains or evaluates releases the GIL, so threads run at once on objects of their own; a
run, VecEnv or env takes one thread at a time (a second thread's call while one is inside raises
nasrl.Error; the thread inside may call again, as a train callback does). Bad input raises
nasrl.Error, a ValueError, with the C++ library's message.
"""

from . import _core
from ._core import Architecture, Error, ObsNorm, Policy, PpoConfig, SearchSpace, TrainingDiverged
from . import deploy, envs, eval  # noqa: A004 (nasrl.eval, as the C++ namespace)
from .training import HyperPpo, Ppo

__all__ = [
    "Architecture",
    "Error",
    "HyperPpo",
    "ObsNorm",
    "Policy",
    "Ppo",
    "PpoConfig",
    "SearchSpace",
    "TrainingDiverged",
    "deploy",
    "envs",
    "eval",
]

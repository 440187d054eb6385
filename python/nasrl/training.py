"""PPO and HyperPPO runs: each owns its VecEnv (config.num_envs envs on config.env_threads
threads) and runs the C++ trainer with the GIL released.

train(steps, callback) calls callback(stats) after every iteration with the iteration's
statistics as a dict (a callback returning False stops training). Ctrl-C (or any exception in the
callback) stops after the iteration that is running and is raised from train(); the run is left
between two iterations, so save() and a later train() continue it.
"""

from . import _core, envs

# HyperPPO's critic encodes architectures of up to this many hidden layers (C++ MaxDepth).
MAX_SEARCH_DEPTH = 4


class _Run:
    def __init__(self, impl):
        self._impl = impl

    def train(self, steps, callback=None):
        """Trains for at least `steps` env steps (whole iterations)."""
        self._impl.train(int(steps), callback)
        return self

    def save(self, path):
        """A checkpoint from which load() resumes the run bitwise exactly."""
        self._impl.save(str(path))

    def load(self, path):
        """Loads a checkpoint of a run with the same configuration; a refused one (nasrl.Error)
        leaves the run as it was."""
        self._impl.load(str(path))

    iteration = property(lambda self: self._impl.iteration)
    env_steps = property(lambda self: self._impl.env_steps)
    learning_rate = property(lambda self: self._impl.learning_rate)
    config = property(lambda self: self._impl.config, doc="a copy of the run's PpoConfig")
    last_stats = property(lambda self: self._impl.last_stats)
    obs_norm = property(lambda self: self._impl.obs_norm, doc="a copy of the statistics")

    def _eval_args(self, episodes, num_envs, env_seed, seed, threads):
        if env_seed is None:
            env_seed = _core.stream_seed(self.config.seed, "evaluation_envs")
        return dict(episodes=episodes, num_envs=num_envs, env_seed=env_seed, seed=seed,
                    threads=threads)


def _seeds(config, seed, env_seed):
    return (config.seed if seed is None else seed), (config.seed if env_seed is None else env_seed)


class Ppo(_Run):
    """Regular PPO with one MLP policy (config.policy_hidden) on `env`.

    seed seeds the trainer (initial weights, action noise, minibatches) and env_seed the VecEnv;
    both default to config.seed. env_config holds the env's options (see nasrl.envs)."""

    def __init__(self, config=None, env="pendulum", env_config=None, seed=None, env_seed=None):
        config = _core.PpoConfig() if config is None else config
        seed, env_seed = _seeds(config, seed, env_seed)
        family = envs._family(env)
        self.env = family.lower()
        super().__init__(getattr(_core, family + "Ppo")(config, dict(env_config or {}), env_seed, seed))

    @property
    def policy(self):
        """A copy of the policy, with a copy of the observation statistics."""
        return self._impl.policy

    def evaluate(self, episodes=10, num_envs=64, env_seed=None, seed=0, threads=0):
        """The policy's deterministic return over `episodes` on num_envs fresh envs (an
        ArchitectureResult, with the env's metrics)."""
        return self._impl.evaluate(**self._eval_args(episodes, num_envs, env_seed, seed, threads))


class Ghn:
    """The graph hypernetwork of a HyperPpo run."""

    def __init__(self, run):
        self._run = run

    def estimate(self, arch):
        """The policy the GHN estimates for `arch` (an Architecture or text like '64-32'), with
        a copy of the run's observation statistics."""
        if isinstance(arch, str):
            arch = _core.Architecture.parse(arch)
        return self._run._impl.estimate(arch)


class HyperPpo(_Run):
    """HyperPPO: PPO whose policies a graph hypernetwork estimates, training every architecture
    of `space` (a SearchSpace of at most MAX_SEARCH_DEPTH hidden layers) at once."""

    def __init__(self, space, config=None, env="pendulum", env_config=None, seed=None,
                 env_seed=None):
        config = _core.PpoConfig() if config is None else config
        seed, env_seed = _seeds(config, seed, env_seed)
        family = envs._family(env)
        self.env = family.lower()
        self._space = space
        super().__init__(
            getattr(_core, family + "HyperPpo")(config, space, dict(env_config or {}), env_seed, seed)
        )
        self.ghn = Ghn(self)

    @property
    def space(self):
        return self._space

    def evaluate_all(self, episodes=3, num_envs=64, env_seed=None, seed=0, threads=0):
        """Every architecture of the space with the GHN's weights: a list of ArchitectureResult
        in search-space order (see nasrl.eval.evaluate_all)."""
        return self._impl.evaluate_all(**self._eval_args(episodes, num_envs, env_seed, seed, threads))

#pragma once
// Everything Python gets for one environment type E: its env classes (env_classes.hpp), PPO and
// HyperPPO runs that own their VecEnv, and their evaluation. A translation unit per environment
// specialises EnvTraits<E> and calls bind_env_family<E>; the Python package (nasrl/envs.py,
// nasrl/training.py) wraps the classes.

#include <pybind11/stl.h>

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nasrl/arch/search_space.hpp>
#include <nasrl/core/error.hpp>
#include <nasrl/core/rng.hpp>
#include <nasrl/env/vec_env.hpp>
#include <nasrl/eval/evaluate.hpp>
#include <nasrl/rl/hyper_ppo.hpp>
#include <nasrl/rl/ppo.hpp>

#include "bindings.hpp"
#include "env_classes.hpp"

namespace nasrl::python {

// The search-space depth HyperPPO's critic encodes (HyperPpo's MaxDepth); one instantiation.
inline constexpr int max_search_depth = 4;

namespace detail {

inline py::dict stats_dict(const rl::IterationStats& s) {
  py::dict out;
  out["iteration"] = s.iteration;
  out["env_steps"] = s.env_steps;
  out["steps_per_second"] = s.steps_per_second;
  out["mean_episode_return"] = s.mean_episode_return;
  out["mean_episode_length"] = s.mean_episode_length;
  out["episodes"] = s.episodes;
  out["policy_loss"] = s.policy_loss;
  out["value_loss"] = s.value_loss;
  out["entropy"] = s.entropy;
  out["approx_kl"] = s.approx_kl;
  out["clip_fraction"] = s.clip_fraction;
  out["grad_norm"] = s.grad_norm;
  out["learning_rate"] = s.learning_rate;
  out["eta_seconds"] = s.eta_seconds;
  return out;
}

inline ObsNorm dynamic_copy(const auto& norm) {
  ObsNorm copy(norm.size(), norm.clip(), norm.epsilon());
  copy.merge(norm.mean(), norm.m2(), norm.count());  // into empty statistics: exact
  return copy;
}

}  // namespace detail

// A PPO or HyperPPO run with its own VecEnv. The config is checked before any env is built, so a
// bad config gets PpoConfig's error rather than the VecEnv's. Every call on it goes through
// enter() (one Python thread at a time, see ThreadGuard).
template <class E, class Trainer>
struct Run {
  template <class... Extra>
  Run(const rl::PpoConfig& config, int groups, const typename E::Config& env_config,
      std::uint64_t env_seed, std::uint64_t seed, Extra&... extra)
      : env_config(env_config),
        envs((rl::validate(config, groups), config.num_envs), env_seed, config.env_threads,
             env_config),
        trainer(config, extra..., envs, core::Rng{seed}) {}

  [[nodiscard]] ThreadGuard::Scope enter(const char* call) const {
    return guard.enter(call, std::is_same_v<Trainer, rl::Ppo<E>> ? "Ppo" : "HyperPpo", "('",
                       EnvTraits<E>::name, "')");
  }

  typename E::Config env_config;
  env::VecEnv<E> envs;
  Trainer trainer;
  mutable ThreadGuard guard;
};

// train(steps, callback): the GIL is released while the trainer runs and taken for the callback
// after each iteration; a pending signal (Ctrl-C) or an exception in the callback stops training
// after that iteration and is raised from train(), the run left between two iterations.
template <class R>
void train(R& run, long steps, const py::object& callback) {
  const auto scope = run.enter("train");
  std::optional<py::error_already_set> raised;
  {
    py::gil_scoped_release release;
    run.trainer.train(steps, [&](const rl::IterationStats& stats) {
      py::gil_scoped_acquire acquire;
      try {
        if (!callback.is_none()) {
          const py::object answer = callback(detail::stats_dict(stats));
          if (answer.is(py::bool_(false))) run.trainer.request_stop();
        }
        if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      } catch (py::error_already_set& error) {
        raised.emplace(std::move(error));
        run.trainer.request_stop();
      }
    });
  }
  if (raised) {
    raised->restore();
    throw py::error_already_set();
  }
}

// The evaluation metrics of E's episodes (EnvTraits<E>::metrics), where E has any.
template <class E>
auto metrics_hook() {
  if constexpr (requires(const std::vector<typename E::Info>& infos) {
                  EnvTraits<E>::metrics(infos);
                })
    return [](const std::vector<typename E::Info>& infos) { return EnvTraits<E>::metrics(infos); };
  else
    return eval::NoMetrics{};
}

inline eval::EvalOptions eval_options(int episodes, std::uint64_t seed) {
  eval::EvalOptions options;
  options.episodes = episodes;
  options.seed = seed;
  return options;
}

template <class E>
env::VecEnv<E> eval_envs(const typename E::Config& config, Index num_envs, std::uint64_t seed,
                         int threads) {
  return env::VecEnv<E>(num_envs, seed, threads, config);
}

// The read-only property `name` of a run: get(run), entered as the call `name`.
template <class Cls, class Get>
void guarded_property(Cls& cls, const char* name, Get get) {
  using R = typename Cls::type;
  cls.def_property_readonly(name, [name, get](const R& run) {
    const auto scope = run.enter(name);
    return get(run);
  });
}

template <class Cls>
void bind_trainer_common(Cls& cls) {
  using R = typename Cls::type;
  cls.def("train", &train<R>, py::arg("steps"), py::arg("callback") = py::none())
      .def(
          "save",
          [](R& run, const std::string& path) {
            const auto scope = run.enter("save");
            py::gil_scoped_release release;
            run.trainer.save_checkpoint(path);
          },
          py::arg("path"))
      .def(
          "load",
          [](R& run, const std::string& path) {
            const auto scope = run.enter("load");
            py::gil_scoped_release release;
            run.trainer.load_checkpoint(path);
          },
          py::arg("path"));
  guarded_property(cls, "iteration", [](const R& run) { return run.trainer.iteration(); });
  guarded_property(cls, "env_steps", [](const R& run) { return run.trainer.env_steps(); });
  guarded_property(cls, "learning_rate", [](const R& run) { return run.trainer.learning_rate(); });
  guarded_property(cls, "config", [](const R& run) { return run.trainer.config(); });
  guarded_property(cls, "last_stats",
                   [](const R& run) { return detail::stats_dict(run.trainer.last_stats()); });
  guarded_property(cls, "obs_norm",
                   [](const R& run) { return detail::dynamic_copy(run.trainer.obs_norm()); });
}

template <class E>
void bind_env_family(py::module_& m, const std::string& prefix) {
  auto config_of = [](const py::dict& kwargs) { return EnvTraits<E>::config_of(kwargs); };

  py::class_<SingleEnv<E>>(m, (prefix + "Env").c_str())
      .def(py::init([config_of](const py::kwargs& kwargs) {
        return std::make_unique<SingleEnv<E>>(config_of(kwargs));
      }))
      .def("reset", &SingleEnv<E>::reset, py::arg("seed") = py::none())
      .def("step", &SingleEnv<E>::step, py::arg("action"))
      .def_property_readonly("max_episode_steps", &SingleEnv<E>::max_episode_steps)
      .def_property_readonly_static("obs_dim", [](const py::object&) { return E::obs_dim; })
      .def_property_readonly_static("act_dim", [](const py::object&) { return E::act_dim; });

  py::class_<VecEnvBinding<E>>(m, (prefix + "VecEnv").c_str())
      .def(
          py::init([config_of](Index n, std::uint64_t seed, int threads, const py::kwargs& kwargs) {
            return std::make_unique<VecEnvBinding<E>>(n, seed, threads, config_of(kwargs));
          }),
          py::arg("num_envs"), py::arg("seed"), py::arg("threads"))
      .def("reset", &VecEnvBinding<E>::reset, py::arg("seed") = py::none())
      .def("step", &VecEnvBinding<E>::step, py::arg("actions"))
      .def_property_readonly("num_envs", &VecEnvBinding<E>::size)
      .def_property_readonly("threads", &VecEnvBinding<E>::threads);

  using PpoRun = Run<E, rl::Ppo<E>>;
  py::class_<PpoRun> ppo(m, (prefix + "Ppo").c_str());
  ppo.def(py::init([config_of](const rl::PpoConfig& config, const py::dict& env_config,
                               std::uint64_t env_seed, std::uint64_t seed) {
            return std::make_unique<PpoRun>(config, 1, config_of(env_config), env_seed, seed);
          }),
          py::arg("config"), py::arg("env_config"), py::arg("env_seed"), py::arg("seed"))
      .def(
          "evaluate",
          [](PpoRun& run, int episodes, Index num_envs, std::uint64_t env_seed, std::uint64_t seed,
             int threads) {
            const auto scope = run.enter("evaluate");
            py::gil_scoped_release release;
            auto envs = eval_envs<E>(run.env_config, num_envs, env_seed,
                                     threads > 0 ? threads : run.trainer.config().env_threads);
            return eval::evaluate_policy(run.trainer.policy(), envs, run.trainer.obs_norm(),
                                         eval_options(episodes, seed), metrics_hook<E>());
          },
          py::arg("episodes"), py::arg("num_envs"), py::arg("env_seed"), py::arg("seed"),
          py::arg("threads"));
  bind_trainer_common(ppo);
  guarded_property(ppo, "policy", [](const PpoRun& run) {
    return Policy(run.trainer.policy(), detail::dynamic_copy(run.trainer.obs_norm()));
  });

  using Hyper = rl::HyperPpo<E, max_search_depth>;
  using HyperRun = Run<E, Hyper>;
  py::class_<HyperRun> hyper(m, (prefix + "HyperPpo").c_str());
  hyper
      .def(py::init([config_of](const rl::PpoConfig& config, arch::SearchSpace& space,
                                const py::dict& env_config, std::uint64_t env_seed,
                                std::uint64_t seed) {
             return std::make_unique<HyperRun>(config, config.meta_batch, config_of(env_config),
                                               env_seed, seed, space);
           }),
           py::arg("config"), py::arg("space"), py::arg("env_config"), py::arg("env_seed"),
           py::arg("seed"), py::keep_alive<1, 3>())
      .def(
          "estimate",
          [](const HyperRun& run, const arch::Architecture& arch) {
            const auto scope = run.enter("estimate");
            py::gil_scoped_release release;
            return Policy(run.trainer.ghn().estimate(arch),
                          detail::dynamic_copy(run.trainer.obs_norm()));
          },
          py::arg("arch"))
      .def(
          "evaluate_all",
          [](HyperRun& run, int episodes, Index num_envs, std::uint64_t env_seed,
             std::uint64_t seed, int threads) {
            const auto scope = run.enter("evaluate_all");
            py::gil_scoped_release release;
            auto envs = eval_envs<E>(run.env_config, num_envs, env_seed,
                                     threads > 0 ? threads : run.trainer.config().env_threads);
            const auto& space = run.trainer.space();
            return eval::evaluate_all(
                [&](std::size_t i) { return run.trainer.ghn().estimate(space.at(i)); },
                space.size(), envs, run.trainer.obs_norm(), eval_options(episodes, seed),
                metrics_hook<E>());
          },
          py::arg("episodes"), py::arg("num_envs"), py::arg("env_seed"), py::arg("seed"),
          py::arg("threads"));
  bind_trainer_common(hyper);
  guarded_property(hyper, "space", [](const HyperRun& run) { return run.trainer.space(); });
}

}  // namespace nasrl::python

#pragma once
// Everything Python gets for one environment type E: the env (Gymnasium's Env API), its VecEnv
// (Gymnasium 1.x's vector API, same-step autoreset), PPO and HyperPPO runs that own their VecEnv,
// and their evaluation. A translation unit per environment specialises EnvTraits<E> and calls
// bind_env_family<E>; the Python package (nasrl/envs.py, nasrl/training.py) wraps the classes.
//
// EnvTraits<E> provides: name; config_of(py::dict) -> E::Config (read_options: unknown keys are
// errors);
// visit_info(info, f) calling f(name, value) for every info field (double, bool, int or
// std::array<double, K>); metrics(infos) -> std::map<std::string, double> per evaluation episode.

#include <pybind11/stl.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include <nasrl/arch/search_space.hpp>
#include <nasrl/core/error.hpp>
#include <nasrl/core/rng.hpp>
#include <nasrl/env/vec_env.hpp>
#include <nasrl/eval/evaluate.hpp>
#include <nasrl/rl/hyper_ppo.hpp>
#include <nasrl/rl/ppo.hpp>

#include "bindings.hpp"

namespace nasrl::python {

template <class E>
struct EnvTraits;

// The search-space depth HyperPPO's critic encodes (HyperPpo's MaxDepth); one instantiation.
inline constexpr int max_search_depth = 4;

namespace detail {

template <class T>
struct is_std_array : std::false_type {};
template <class T, std::size_t K>
struct is_std_array<std::array<T, K>> : std::true_type {};

template <class E>
py::dict info_dict(const typename E::Info& info) {
  py::dict out;
  EnvTraits<E>::visit_info(info, [&](const char* name, const auto& value) {
    using T = std::decay_t<decltype(value)>;
    if constexpr (is_std_array<T>::value)
      out[name] = DoubleArray(static_cast<py::ssize_t>(value.size()), value.data());
    else
      out[name] = value;
  });
  return out;
}

// One array per info field over all envs, (n,) or (n, K), filled in C++ field by field.
template <class E>
py::dict info_arrays(const std::vector<typename E::Info>& infos) {
  py::dict out;
  std::vector<void*> columns;
  const auto n = static_cast<py::ssize_t>(infos.size());
  EnvTraits<E>::visit_info(typename E::Info{}, [&](const char* name, const auto& value) {
    using T = std::decay_t<decltype(value)>;
    if constexpr (is_std_array<T>::value) {
      py::array_t<double> array({n, static_cast<py::ssize_t>(value.size())});
      columns.push_back(array.mutable_data());
      out[name] = array;
    } else {
      py::array_t<T> array(n);
      columns.push_back(array.mutable_data());
      out[name] = array;
    }
  });
  for (std::size_t i = 0; i < infos.size(); ++i) {
    std::size_t k = 0;
    EnvTraits<E>::visit_info(infos[i], [&](const char*, const auto& value) {
      using T = std::decay_t<decltype(value)>;
      if constexpr (is_std_array<T>::value)
        std::copy(value.begin(), value.end(),
                  static_cast<double*>(columns[k++]) + i * value.size());
      else
        static_cast<T*>(columns[k++])[i] = value;
    });
  }
  return out;
}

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

inline std::uint64_t entropy_seed() {
  std::random_device device;
  return (static_cast<std::uint64_t>(device()) << 32) ^ device();
}

}  // namespace detail

// Gymnasium's Env: reset(seed) starts an episode with E::reset(seed) exactly (the C++ trajectory
// of that seed); reset() without a seed continues the stream of the last seed given (or of an
// entropy seed), as Gymnasium's np_random does.
template <class E>
class SingleEnv {
 public:
  explicit SingleEnv(const typename E::Config& config) : env_(config) {}

  py::tuple reset(std::optional<std::uint64_t> seed) {
    if (seed || !seeded_) {
      seeds_ = core::Rng(seed.value_or(detail::entropy_seed()));
      seeded_ = true;
    }
    const std::uint64_t episode_seed = seed ? *seed : seeds_.next_u64();
    typename E::Observation obs;
    {
      py::gil_scoped_release release;
      obs = env_.reset(episode_seed);
    }
    running_ = true;
    return py::make_tuple(DoubleArray(E::obs_dim, obs.data()), py::dict());
  }

  py::tuple step(const DoubleArray& action) {
    const char* name = EnvTraits<E>::name;
    core::require(action.ndim() == 1 && action.shape(0) == E::act_dim, name, ".step: action of ",
                  action.ndim(), " dimensions and ", action.size(), " entries, expected shape (",
                  E::act_dim, ",)");
    core::require(running_, name,
                  ".step: no episode is running (before the first reset() or "
                  "after terminated / truncated), call reset() first");
    const typename E::Action a = Eigen::Map<const typename E::Action>(action.data());
    env::Step<E::obs_dim, typename E::Info> result;
    {
      py::gil_scoped_release release;
      result = env_.step(a);
    }
    running_ = !result.terminated && !result.truncated;
    return py::make_tuple(DoubleArray(E::obs_dim, result.observation.data()), result.reward,
                          result.terminated, result.truncated, detail::info_dict<E>(result.info));
  }

  [[nodiscard]] int max_episode_steps() const { return env_.max_episode_steps(); }
  E& env() { return env_; }

 private:
  E env_;
  core::Rng seeds_{0};
  bool seeded_ = false;
  bool running_ = false;
};

// Gymnasium 1.x's VectorEnv with autoreset mode SAME_STEP, as the C++ VecEnv resets within the
// step: an env whose episode ended returns the new episode's first observation, and the ended
// one's last observation is in infos["final_obs"] (rows where infos["_final_obs"]).
template <class E>
class VecEnvBinding {
 public:
  VecEnvBinding(Index n, std::uint64_t seed, int threads, typename E::Config config)
      : seed_(seed), threads_(threads), config_(std::move(config)) {
    envs_ = std::make_unique<env::VecEnv<E>>(n, seed_, threads_, config_);
  }

  py::tuple reset(std::optional<std::uint64_t> seed) {
    if (seed) {  // every episode-seed stream restarts from `seed`: rebuilt as at construction
      auto rebuilt = std::make_unique<env::VecEnv<E>>(envs_->size(), *seed, threads_, config_);
      envs_ = std::move(rebuilt);
      seed_ = *seed;
    }
    {
      py::gil_scoped_release release;
      envs_->reset();
    }
    started_ = true;
    return py::make_tuple(observations(envs_->observations()), py::dict());
  }

  py::tuple step(const DoubleArray& actions) {
    const Index n = envs_->size();
    const char* name = EnvTraits<E>::name;
    core::require(actions.ndim() == 2 && actions.shape(0) == n && actions.shape(1) == E::act_dim,
                  "VecEnv('", name, "').step: actions of ", actions.ndim(), " dimensions and ",
                  actions.size(), " entries, expected shape (", n, ", ", E::act_dim, ")");
    core::require(started_, "VecEnv('", name, "').step: call reset() first");
    // (n, act_dim) in C order is the act_dim x n column-major batch VecEnv reads in place.
    const Eigen::Map<const Matrix<double>> batch(actions.data(), E::act_dim, n);
    {
      py::gil_scoped_release release;
      envs_->step(batch);
    }
    py::array_t<bool> terminated(n), truncated(n);
    bool any_ended = false;
    for (Index i = 0; i < n; ++i) {
      const auto u = static_cast<std::size_t>(i);
      terminated.mutable_data()[i] = envs_->terminated()[u] != 0;
      truncated.mutable_data()[i] = envs_->truncated()[u] != 0;
      any_ended = any_ended || terminated.data()[i] || truncated.data()[i];
    }
    py::dict infos = detail::info_arrays<E>(envs_->infos());
    // As Gymnasium's vector envs: the keys of ended episodes only in a step where one ended.
    if (any_ended) add_ended_episodes(infos, terminated, truncated);
    return py::make_tuple(observations(envs_->observations()),
                          DoubleArray(n, envs_->rewards().data()), terminated, truncated, infos);
  }

  [[nodiscard]] Index size() const { return envs_->size(); }
  [[nodiscard]] int threads() const { return envs_->threads(); }

 private:
  static py::array_t<double> observations(const Matrix<double>& columns) {
    return rows_of_columns(columns.data(), columns.cols(), columns.rows());
  }

  void add_ended_episodes(py::dict& infos, const py::array_t<bool>& terminated,
                          const py::array_t<bool>& truncated) {
    const Index n = envs_->size();
    py::array_t<bool> ended(n);
    for (Index i = 0; i < n; ++i)
      ended.mutable_data()[i] = terminated.data()[i] || truncated.data()[i];
    infos["final_info"] = infos.attr("copy")();
    infos["_final_info"] = ended;
    infos["final_obs"] = observations(envs_->final_observations());
    infos["_final_obs"] = ended;
    py::array_t<double> episode_return(n), episode_length(n);
    std::fill_n(episode_return.mutable_data(), n, 0.0);
    std::fill_n(episode_length.mutable_data(), n, 0.0);
    for (const auto& record : envs_->finished_episodes()) {
      episode_return.mutable_data()[record.env_index] = record.episode_return;
      episode_length.mutable_data()[record.env_index] = record.length;
    }
    envs_->clear_finished_episodes();
    py::dict episode;
    episode["r"] = episode_return;
    episode["l"] = episode_length;
    infos["episode"] = episode;
    infos["_episode"] = ended;
  }

  std::uint64_t seed_;
  int threads_;
  typename E::Config config_;
  std::unique_ptr<env::VecEnv<E>> envs_;
  bool started_ = false;
};

// A PPO or HyperPPO run with its own VecEnv. The config is checked before any env is built, so a
// bad config gets PpoConfig's error rather than the VecEnv's.
template <class E, class Trainer>
struct Run {
  template <class... Extra>
  Run(const rl::PpoConfig& config, int groups, const typename E::Config& env_config,
      std::uint64_t env_seed, std::uint64_t seed, Extra&... extra)
      : env_config(env_config),
        envs((rl::validate(config, groups), config.num_envs), env_seed, config.env_threads,
             env_config),
        trainer(config, extra..., envs, core::Rng{seed}) {}

  typename E::Config env_config;
  env::VecEnv<E> envs;
  Trainer trainer;
};

// train(steps, callback): the GIL is released while the trainer runs and taken for the callback
// after each iteration; a pending signal (Ctrl-C) or an exception in the callback stops training
// after that iteration and is raised from train(), the run left between two iterations.
template <class R>
void train(R& run, long steps, const py::object& callback) {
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

template <class Cls>
void bind_trainer_common(Cls& cls) {
  using R = typename Cls::type;
  cls.def("train", &train<R>, py::arg("steps"), py::arg("callback") = py::none())
      .def(
          "save",
          [](R& run, const std::string& path) {
            py::gil_scoped_release release;
            run.trainer.save_checkpoint(path);
          },
          py::arg("path"))
      .def(
          "load",
          [](R& run, const std::string& path) {
            py::gil_scoped_release release;
            run.trainer.load_checkpoint(path);
          },
          py::arg("path"))
      .def_property_readonly("iteration", [](const R& run) { return run.trainer.iteration(); })
      .def_property_readonly("env_steps", [](const R& run) { return run.trainer.env_steps(); })
      .def_property_readonly("learning_rate",
                             [](const R& run) { return run.trainer.learning_rate(); })
      .def_property_readonly("config", [](const R& run) { return run.trainer.config(); })
      .def_property_readonly(
          "last_stats", [](const R& run) { return detail::stats_dict(run.trainer.last_stats()); })
      .def_property_readonly(
          "obs_norm", [](const R& run) { return detail::dynamic_copy(run.trainer.obs_norm()); });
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
      .def_property_readonly("policy",
                             [](const PpoRun& run) {
                               return Policy(run.trainer.policy(),
                                             detail::dynamic_copy(run.trainer.obs_norm()));
                             })
      .def(
          "evaluate",
          [](PpoRun& run, int episodes, Index num_envs, std::uint64_t env_seed, std::uint64_t seed,
             int threads) {
            py::gil_scoped_release release;
            auto envs = eval_envs<E>(run.env_config, num_envs, env_seed,
                                     threads > 0 ? threads : run.trainer.config().env_threads);
            return eval::evaluate_policy(run.trainer.policy(), envs, run.trainer.obs_norm(),
                                         eval_options(episodes, seed), metrics_hook<E>());
          },
          py::arg("episodes"), py::arg("num_envs"), py::arg("env_seed"), py::arg("seed"),
          py::arg("threads"));
  bind_trainer_common(ppo);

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
      .def_property_readonly("space", [](const HyperRun& run) { return run.trainer.space(); })
      .def(
          "estimate",
          [](const HyperRun& run, const arch::Architecture& arch) {
            py::gil_scoped_release release;
            return Policy(run.trainer.ghn().estimate(arch),
                          detail::dynamic_copy(run.trainer.obs_norm()));
          },
          py::arg("arch"))
      .def(
          "evaluate_all",
          [](HyperRun& run, int episodes, Index num_envs, std::uint64_t env_seed,
             std::uint64_t seed, int threads) {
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
}

// An env option: its Python keyword and the config field it sets.
struct Option {
  const char* name;
  std::variant<int*, double*, bool*, std::string*, std::array<double, 4>*> field;
};

// Reads each option present in `kwargs` into its field. An unknown keyword, or a value of another
// type, is an error naming it (and the known keywords, or the type expected).
inline void read_options(const py::dict& kwargs, const char* who,
                         std::initializer_list<Option> options) {
  for (const auto& item : kwargs) {
    const auto key = py::str(item.first).cast<std::string>();
    const Option* option = nullptr;
    std::string known;
    for (const Option& candidate : options) {
      if (key == candidate.name) option = &candidate;
      if (!known.empty()) known += ", ";
      known += candidate.name;
    }
    if (option == nullptr)
      core::fail(who, ": unknown option '", key, "', expected one of: ", known);
    std::visit(
        [&](auto* field) {
          using T = std::remove_pointer_t<decltype(field)>;
          try {
            *field = py::reinterpret_borrow<py::object>(item.second).cast<T>();
          } catch (const py::cast_error&) {
            core::fail(who, ": option '", key, "' = ", py::repr(item.second).cast<std::string>(),
                       ", expected a value of type ", py::type_id<T>());
          }
        },
        option->field);
  }
}

}  // namespace nasrl::python

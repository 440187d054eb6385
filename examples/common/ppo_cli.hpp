#pragma once
// One CLI11 flag per PpoConfig field, generated from rl::visit_fields so that a new config field
// becomes a flag of every example without touching them: field "num_envs" -> "--num-envs".
// Enums take the names config_json.hpp uses, bools take true/false, vectors take a list.
// Call it after loading a --config JSON into `config`, so that the shown defaults are the values
// the run will use and every flag overrides its field.

#include <CLI/CLI.hpp>

#include <exception>
#include <filesystem>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "help_format.hpp"
#include "nasrl/core/communicator.hpp"
#include "nasrl/rl/config.hpp"
#include "nasrl/rl/config_json.hpp"

namespace nasrl_examples {

namespace detail {

inline std::string field_help(const std::string& name) {
  static const std::map<std::string, std::string> help{
      {"num_envs", "parallel environments"},
      {"rollout_steps", "steps per environment per iteration"},
      {"env_threads", "environment worker threads"},
      {"seed", "seed of everything"},
      {"epochs", "epochs per iteration"},
      {"minibatches", "minibatches per epoch"},
      {"learning_rate", "initial learning rate"},
      {"lr_schedule", "learning-rate schedule: constant or linear"},
      {"final_learning_rate", "learning rate at the end of a linear schedule"},
      {"kl_adaptive", "KL-adaptive learning rate (overrides --lr-schedule)"},
      {"target_kl", "target KL of the adaptive learning rate"},
      {"max_learning_rate", "upper bound of the adaptive learning rate"},
      {"min_learning_rate", "lower bound of the adaptive learning rate"},
      {"adam_epsilon", "Adam epsilon"},
      {"max_grad_norm", "global gradient-norm clip"},
      {"gamma", "discount"},
      {"gae_lambda", "GAE lambda"},
      {"clip", "PPO ratio clip epsilon"},
      {"clip_mode", "ratio clip: symmetric or inverse"},
      {"value_clip", "value-loss clip"},
      {"value_coef", "value-loss coefficient"},
      {"entropy_coef", "entropy bonus"},
      {"normalize_advantages", "normalise advantages per minibatch"},
      {"normalize_observations", "running observation normalisation"},
      {"normalize_returns", "running return normalisation"},
      {"reward_scale", "reward scale"},
      {"initial_log_std", "initial policy log-std"},
      {"policy_hidden", "hidden widths of the fixed PPO policy"},
      {"meta_batch", "architectures per iteration (HyperPPO)"},
      {"sampler", "architecture sampler: biased, uniform or sequential (HyperPPO)"},
      {"std_mode", "csd (shared log-std) or vsd (one per architecture) (HyperPPO)"},
      {"progress", "progress line on stderr"},
      {"csv_log", "per-iteration CSV (examples default to their output folder)"},
      {"checkpoint", "checkpoint path (examples default to their output folder)"},
      {"checkpoint_every", "iterations between checkpoints"},
  };
  const auto it = help.find(name);
  return it == help.end() ? "PpoConfig::" + name : it->second;
}

// Short names kept from the first examples; each is added beside the long one.
inline std::string short_alias(const std::string& name) {
  static const std::map<std::string, std::string> alias{
      {"num_envs", "--envs"},    {"env_threads", "--threads"},  {"rollout_steps", "--rollout"},
      {"learning_rate", "--lr"}, {"policy_hidden", "--hidden"}, {"std_mode", "--std"},
  };
  const auto it = alias.find(name);
  return it == alias.end() ? "" : it->second;
}

inline std::string flag_names(const std::string& name) {
  std::string flag = "--" + name;
  for (char& c : flag)
    if (c == '_') c = '-';
  const std::string alias = short_alias(name);
  return alias.empty() ? flag : flag + "," + alias;
}

inline std::string enum_name(nasrl::arch::SamplingMode mode) {
  return nasrl::rl::sampling_mode_name(mode);
}
inline std::string enum_name(nasrl::core::Schedule schedule) {
  return nasrl::core::to_string(schedule);
}
inline std::string enum_name(nasrl::rl::ClipMode mode) {
  return nasrl::rl::to_string(mode);
}
inline std::string enum_name(nasrl::rl::StdMode mode) {
  return nasrl::rl::to_string(mode);
}

template <class Enum>
Enum parse_enum(const std::string& text) {
  if constexpr (std::is_same_v<Enum, nasrl::arch::SamplingMode>)
    return nasrl::arch::parse_sampling_mode(text);
  else if constexpr (std::is_same_v<Enum, nasrl::core::Schedule>)
    return nasrl::core::schedule_from_string(text);
  else if constexpr (std::is_same_v<Enum, nasrl::rl::ClipMode>)
    return nasrl::rl::clip_mode_from_string(text);
  else
    return nasrl::rl::std_mode_from_string(text);
}

}  // namespace detail

// Reads the --config PpoConfig JSON (its path into `path`) before CLI11 parses the other flags, so
// that every flag then overrides its field. A refused file is printed (and aborts every MPI rank);
// the caller then exits with status 1.
inline bool load_config_flag(int argc, char** argv, nasrl::rl::PpoConfig& config, std::string& path,
                             nasrl::core::Communicator& comm, const char* program) {
  for (int i = 1; i + 1 < argc; ++i)
    if (std::string(argv[i]) == "--config") path = argv[i + 1];
  if (path.empty()) return true;
  try {
    config = nasrl::rl::load_config(path, config);
    return true;
  } catch (const std::exception& error) {
    if (comm.size() > 1) comm.abort(error.what());
    std::cerr << program << ": " << error.what() << "\n";
    return false;
  }
}

// The flags form the group ppo_group, which --help lists last (help_format.hpp).
inline void add_ppo_config_options(CLI::App& app, nasrl::rl::PpoConfig& config) {
  nasrl::rl::visit_fields(config, [&](const char* name, auto& value) {
    using T = std::decay_t<decltype(value)>;
    const std::string names = detail::flag_names(name);
    const std::string help = detail::field_help(name);
    if constexpr (std::is_enum_v<T>) {
      app.add_option_function<std::string>(
             names,
             [&value, flag = std::string(name)](const std::string& text) {
               try {
                 value = detail::parse_enum<T>(text);
               } catch (const std::exception& error) {
                 throw CLI::ValidationError(flag, error.what());
               }
             },
             help)
          ->default_str(detail::enum_name(value))
          ->group(ppo_group);
    } else if constexpr (std::is_same_v<T, bool>) {
      app.add_option(names, value, help + " (true/false)")
          ->default_str(value ? "true" : "false")
          ->group(ppo_group);
    } else if constexpr (std::is_same_v<T, std::vector<long>>) {
      std::ostringstream shown;
      for (std::size_t i = 0; i < value.size(); ++i) shown << (i ? " " : "") << value[i];
      app.add_option(names, value, help + " (a list)")->default_str(shown.str())->group(ppo_group);
    } else {
      app.add_option(names, value, help)->capture_default_str()->group(ppo_group);
    }
  });
}

// The log and checkpoint go to `out` unless given on the command line (a --config JSON of an
// earlier run names that run's files).
inline void default_outputs_to(const CLI::App& app, const std::filesystem::path& out,
                               nasrl::rl::PpoConfig& config) {
  if (app.count("--csv-log") == 0) config.csv_log = (out / "train.csv").string();
  if (app.count("--checkpoint") == 0) config.checkpoint = (out / "checkpoint.ckpt").string();
}

}  // namespace nasrl_examples

#pragma once
// Fine-tuning one architecture of a HyperPPO run with regular PPO (seed 000's Table I compares
// the GHN's estimate with PPO from scratch; this is the third column): the PPO trainer starts from
// the GHN's estimated weights and the HyperPPO trainer's observation normaliser, so that its
// policy's mean action is exactly the estimate's that the search evaluated. The critic, the Adam
// moments and the return normaliser start fresh: the HyperPPO critic reads architecture features
// that a single-architecture critic has no use for.

#include <string>

#include "nasrl/arch/architecture.hpp"
#include "nasrl/core/error.hpp"
#include "nasrl/rl/hyper_ppo.hpp"
#include "nasrl/rl/ppo.hpp"

namespace nasrl::rl {

// The PPO configuration for fine-tuning `arch`: `base` with the architecture's hidden widths.
inline PpoConfig finetune_config(PpoConfig base, const arch::Architecture& arch) {
  base.policy_hidden.assign(arch.widths().begin(), arch.widths().end());
  return base;
}

// Where fine-tuning's exploration noise starts. The search's CSD log-std has shrunk by the end of
// a run (about -2.2 per action after 12 M quadrotor steps, std 0.11): fine-tuning from there
// explores little, and in the main job it ended farther from the goal than from the config's
// initial log-std (benchmarks/README, "Fine-tuning").
enum class StartingLogStd {
  initial,  // PpoConfig::initial_log_std, as PPO from scratch
  search,   // the log-std HyperPPO trained for the architecture
};

// Makes `ppo` (built from finetune_config(..., arch), not trained yet) start where `trained` left
// `arch`: its estimated weights and the observation normaliser, and the chosen log-std.
template <env::Env E, int MaxDepth, class Scalar, ghn::GhnConfig Config>
void start_from_estimate(Ppo<E, Scalar>& ppo, const HyperPpo<E, MaxDepth, Scalar, Config>& trained,
                         const arch::Architecture& arch,
                         StartingLogStd log_std = StartingLogStd::initial) {
  auto estimate = trained.ghn().estimate(arch);
  core::require(ppo.policy().hidden_widths() == estimate.hidden_widths(),
                "start_from_estimate: the PPO policy's hidden widths differ from architecture ",
                arch.to_string(), ", expected a Ppo built from finetune_config(config, arch)");
  ppo.set_obs_norm(trained.obs_norm());  // throws, changing nothing, once ppo has trained
  ppo.policy() = std::move(estimate);
  if (log_std == StartingLogStd::search)
    ppo.log_std().of(0).value = trained.log_std().of(trained.space().index_of(arch)).value;
}

}  // namespace nasrl::rl

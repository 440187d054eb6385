#pragma once
// What the HyperPPO drivers (hyperppo_quadrotor, hyperppo_walker) share on their command line:
// the run (steps, output folder, resume, PpoConfig JSON) and the search after training (staged
// evaluation, probe curve, fine-tuning), as the base of each driver's Options, with the flags and
// their checks defined once. A driver sets its own defaults in its Options' constructor.

#include <CLI/CLI.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "nasrl/core/error.hpp"

namespace nasrl_examples {

struct SearchOptions {
  long steps = 20'000'000;
  std::string out;
  std::string resume;
  std::string config_json;
  // Staged evaluation: every evaluated architecture on eval_episodes, then the stage_keep[k] best
  // of each size class on stage_episodes[k] fresh episodes.
  int eval_episodes = 2;
  std::vector<int> stage_episodes = {20, 100};
  std::vector<int> stage_keep = {8, 3};
  double classes_per_octave = 2.0;
  int eval_envs = 128;
  int probe_archs = 8;
  int probe_every = 40;     // iterations
  long finetune_steps = 0;  // PPO steps on each fine-tuned candidate (0: the GHN's estimates only)
  int finetune_candidates = 4;
};

// A flag that shows its default in --help, in `group`.
template <class T>
CLI::Option* add_shown(CLI::App& app, const std::string& group, const std::string& name, T& value,
                       const std::string& help) {
  return app.add_option(name, value, help)->capture_default_str()->group(group);
}

// --steps, --out, --config, --resume (group Run).
inline void add_run_options(CLI::App& app, SearchOptions& o) {
  add_shown(app, "Run", "--steps", o.steps, "environment steps of training (a resumed run's too)");
  add_shown(app, "Run", "--out", o.out, "output folder");
  app.add_option("--config", o.config_json, "PpoConfig JSON (flags override it)")->group("Run");
  app.add_option("--resume", o.resume, "continue from this checkpoint")->group("Run");
}

// The staged evaluation and the probe curve (group Search).
inline void add_search_options(CLI::App& app, SearchOptions& o) {
  const std::string group = "Search";
  add_shown(app, group, "--eval-episodes", o.eval_episodes,
            "episodes of every architecture (the first evaluation stage)");
  add_shown(app, group, "--stage-episodes", o.stage_episodes, "fresh episodes of each later stage");
  add_shown(app, group, "--stage-keep", o.stage_keep,
            "architectures per size class promoted into each later stage");
  add_shown(app, group, "--classes-per-octave", o.classes_per_octave,
            "size classes per doubling of the parameter count");
  add_shown(app, group, "--eval-envs", o.eval_envs, "environments of the evaluation");
  add_shown(app, group, "--probe-archs", o.probe_archs,
            "architectures evaluated during training for the probe curve (0 = none)");
  add_shown(app, group, "--probe-every", o.probe_every, "iterations between probe evaluations");
}

// --finetune-steps and --finetune-candidates, in `group`.
inline void add_finetune_options(CLI::App& app, SearchOptions& o, const std::string& group) {
  add_shown(app, group, "--finetune-steps", o.finetune_steps,
            "PPO env steps on each fine-tuned candidate, from the GHN's estimate (0: none)");
  add_shown(app, group, "--finetune-candidates", o.finetune_candidates,
            "at most this many candidates smaller than the GHN's rule pick (one-hidden-layer "
            "architectures, then the best finalist of each size class), until one meets the "
            "export rule");
}

// Every value above in its range, naming the flag.
inline void validate(const SearchOptions& o) {
  using nasrl::core::require;
  require(o.steps > 0, "--steps ", o.steps, ", expected > 0");
  require(o.eval_episodes >= 1, "--eval-episodes ", o.eval_episodes, ", expected >= 1");
  require(o.stage_episodes.size() == o.stage_keep.size(), "--stage-episodes has ",
          o.stage_episodes.size(), " values and --stage-keep ", o.stage_keep.size(),
          ", expected one keep count per stage");
  for (int e : o.stage_episodes) require(e >= 1, "--stage-episodes ", e, ", expected >= 1");
  for (int k : o.stage_keep) require(k >= 1, "--stage-keep ", k, ", expected >= 1");
  require(std::isfinite(o.classes_per_octave) && o.classes_per_octave > 0, "--classes-per-octave ",
          o.classes_per_octave, ", expected a value > 0");
  require(o.eval_envs >= 1, "--eval-envs ", o.eval_envs, ", expected >= 1");
  require(o.probe_archs >= 0, "--probe-archs ", o.probe_archs, ", expected >= 0 (0: none)");
  require(o.probe_every >= 1, "--probe-every ", o.probe_every, ", expected >= 1");
  require(o.finetune_steps >= 0, "--finetune-steps ", o.finetune_steps, ", expected >= 0");
  require(o.finetune_candidates >= 1, "--finetune-candidates ", o.finetune_candidates,
          ", expected >= 1");
}

}  // namespace nasrl_examples

#pragma once
// What the walker examples share: the WalkerConfig flags, the walker settings file and the
// training-curve plot (the evaluation's metrics: eval::walker_metrics).

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "nasrl/core/error.hpp"
#include "nasrl/env/bullet/walker.hpp"
#include "output_files.hpp"

namespace nasrl_examples {

// The walker's flags, in the Walker group of --help.
inline void add_walker_options(CLI::App& app, nasrl::env::bullet::WalkerConfig& walker) {
  app.add_option("--terrain-roughness", walker.terrain_roughness,
                 "walker terrain: 1 = BipedalWalker's, 0 = flat")
      ->capture_default_str()
      ->group("Walker");
  app.add_option("--physics-substeps", walker.physics_substeps,
                 "Bullet steps per 50 Hz control step")
      ->capture_default_str()
      ->group("Walker");
  app.add_option("--episode-steps", walker.max_episode_steps, "control steps per episode")
      ->capture_default_str()
      ->group("Walker");
}

// The walker settings of a run, beside its config.json.
inline void write_walker_config(const std::filesystem::path& path,
                                const nasrl::env::bullet::WalkerConfig& walker) {
  write_text(path, nlohmann::json{{"terrain_roughness", walker.terrain_roughness},
                                  {"physics_substeps", walker.physics_substeps},
                                  {"max_episode_steps", walker.max_episode_steps}}
                           .dump(2) +
                       "\n");
}

// Mean episode return over env steps from a trainer's CSV log (columns 2 and 4).
inline void plot_training_curve(const std::filesystem::path& csv, const std::filesystem::path& png,
                                const std::filesystem::path& script, const std::string& title) {
  write_text(script, "set terminal pngcairo size 700,450\nset output '" + png.string() +
                         "'\nset datafile separator ','\nset xlabel 'env steps'\nset ylabel "
                         "'mean episode return (last 100 episodes)'\nset title '" +
                         title + "'\nplot '" + csv.string() +
                         "' every ::1 using 2:4 with lines notitle\n");
  run_gnuplot(script);
}

}  // namespace nasrl_examples

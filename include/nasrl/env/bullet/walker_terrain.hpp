#pragma once
// The walker's ground: Gym BipedalWalker's smooth (non-hardcore) terrain, a polyline of
// `point_count` heights spaced `step` apart in x. The first `start_pad` points are flat; after
// them the slope follows a damped random walk pulled back towards the base height, seeded by the
// episode's Rng. Kept free of Bullet so that the profile can be tested and plotted on its own.

#include <cmath>
#include <cstddef>
#include <vector>

#include "nasrl/core/error.hpp"
#include "nasrl/core/rng.hpp"

namespace nasrl::env::bullet {

struct WalkerTerrain {
  // BipedalWalker: TERRAIN_STEP = 14 px, TERRAIN_LENGTH = 200, TERRAIN_STARTPAD = 20,
  // TERRAIN_GRASS = 10, TERRAIN_HEIGHT = VIEWPORT_H / SCALE / 4, with SCALE = 30 px per meter.
  static constexpr double scale = 30.0;
  static constexpr double step = 14.0 / scale;
  static constexpr int point_count = 200;
  static constexpr int start_pad = 20;
  static constexpr int grass = 10;
  static constexpr double base_height = 400.0 / scale / 4.0;

  std::vector<double> heights;  // heights[i] is the ground height at x = i * step

  double length() const { return step * static_cast<double>(point_count - 1); }
  double min_height() const;
  double max_height() const;
  // Linear interpolation between the points; clamped to the end points outside [0, length()].
  double height_at(double x) const;
};

// roughness scales the random slope changes: 1 is BipedalWalker's terrain, 0 a flat ground.
inline WalkerTerrain make_walker_terrain(core::Rng& rng, double roughness) {
  core::require(std::isfinite(roughness) && roughness >= 0.0,
                "make_walker_terrain: roughness = ", roughness, ", expected a finite value >= 0");
  WalkerTerrain terrain;
  terrain.heights.resize(WalkerTerrain::point_count);
  double velocity = 0.0;
  double height = WalkerTerrain::base_height;
  for (int i = 0; i < WalkerTerrain::point_count; ++i) {
    const double towards_base = WalkerTerrain::base_height - height;
    velocity = 0.8 * velocity + 0.01 * static_cast<double>((towards_base > 0) - (towards_base < 0));
    if (i > WalkerTerrain::start_pad)
      velocity += roughness * rng.uniform(-1.0, 1.0) / WalkerTerrain::scale;
    height += velocity;
    terrain.heights[static_cast<std::size_t>(i)] = height;
  }
  return terrain;
}

inline double WalkerTerrain::min_height() const {
  double lowest = heights.front();
  for (double h : heights) lowest = std::fmin(lowest, h);
  return lowest;
}

inline double WalkerTerrain::max_height() const {
  double highest = heights.front();
  for (double h : heights) highest = std::fmax(highest, h);
  return highest;
}

inline double WalkerTerrain::height_at(double x) const {
  if (!(x > 0.0)) return heights.front();
  if (x >= length()) return heights.back();
  const auto cell = static_cast<std::size_t>(x / step);
  const double t = x / step - static_cast<double>(cell);
  return heights[cell] + t * (heights[cell + 1] - heights[cell]);
}

}  // namespace nasrl::env::bullet

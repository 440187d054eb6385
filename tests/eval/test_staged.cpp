#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <nasrl/core/rng.hpp>
#include <nasrl/eval/selection.hpp>
#include <nasrl/eval/staged.hpp>
#include <string>
#include <vector>

using namespace nasrl;
using eval::ArchitectureResult;
using eval::ResultTable;

namespace {

// A synthetic search space: 8 size classes of 10 architectures each (params 2^(6+c) + i, one
// class per octave), the true return of architecture i in class c is -2, except one good
// architecture per class (return 0, at a different position in each class). An episode's return
// is the true return plus unit Gaussian noise, drawn from (seed, index, episode), so a 4-episode
// mean has std 0.5 and a 100-episode mean 0.1.
struct NoisySpace {
  static constexpr int classes = 8;
  static constexpr int per_class = 10;
  std::vector<std::vector<std::size_t>> calls;  // the indices of each evaluator call
  std::vector<int> call_episodes;

  static std::size_t count() { return classes * per_class; }
  static int class_of(std::size_t index) { return static_cast<int>(index) / per_class; }
  static bool good(std::size_t index) {
    return static_cast<int>(index) % per_class == (class_of(index) * 3) % per_class;
  }
  static Index params(std::size_t index) {
    return (Index{1} << (6 + class_of(index))) + static_cast<Index>(index % per_class);
  }

  ResultTable operator()(const std::vector<std::size_t>& indices, int episodes,
                         std::uint64_t seed) {
    calls.push_back(indices);
    call_episodes.push_back(episodes);
    ResultTable rows;
    for (std::size_t index : indices) {
      core::Rng rng = core::Rng(seed).split(index);
      double sum = 0.0;
      for (int e = 0; e < episodes; ++e) sum += (good(index) ? 0.0 : -2.0) + rng.normal();
      ArchitectureResult row;
      row.arch = std::string("a").append(std::to_string(index));
      row.params = params(index);
      row.mean_return = sum / episodes;
      row.episodes = episodes;
      rows.push_back(row);
    }
    return rows;
  }
};

eval::StagedOptions one_class_per_octave() {
  eval::StagedOptions options;
  options.stages = {{4, 0}, {20, 4}, {100, 2}};
  options.classes_per_octave = 1.0;
  options.seed = 11;
  return options;
}

}  // namespace

TEST_CASE("staged evaluation finds the good architecture of every size class under noise",
          "[eval]") {
  NoisySpace space;
  const auto result =
      eval::staged_evaluation(std::ref(space), NoisySpace::count(), one_class_per_octave());
  REQUIRE(result.stages.size() == 3);
  CHECK(result.stages[0].size() == NoisySpace::count());
  CHECK(result.stages[1].size() == 4 * NoisySpace::classes);
  REQUIRE(result.finalists().size() == 2 * NoisySpace::classes);
  for (int c = 0; c < NoisySpace::classes; ++c) {
    const ArchitectureResult* best = nullptr;
    for (const auto& row : result.finalists())
      if (NoisySpace::class_of(row.index) == c &&
          (best == nullptr || row.mean_return > best->mean_return))
        best = &row;
    REQUIRE(best != nullptr);
    INFO("class " << c << ": best finalist " << best->arch);
    CHECK(NoisySpace::good(best->index));
    CHECK(best->episodes == 100);
    CHECK(best->mean_return == Approx(0.0).margin(0.4));
  }
}

TEST_CASE("staged evaluation draws fresh episodes per stage and promotes only finalists",
          "[eval]") {
  NoisySpace space;
  const auto result =
      eval::staged_evaluation(std::ref(space), NoisySpace::count(), one_class_per_octave());
  REQUIRE(space.calls.size() == 3);
  CHECK(space.call_episodes == std::vector<int>{4, 20, 100});
  // Each later call evaluates a subset of the previous one, in ascending index order.
  for (std::size_t s = 1; s < space.calls.size(); ++s) {
    CHECK(std::is_sorted(space.calls[s].begin(), space.calls[s].end()));
    for (std::size_t index : space.calls[s])
      CHECK(std::find(space.calls[s - 1].begin(), space.calls[s - 1].end(), index) !=
            space.calls[s - 1].end());
  }
  // `latest` holds each architecture's row of the last stage it reached.
  REQUIRE(result.latest.size() == NoisySpace::count());
  for (const auto& row : result.finalists()) CHECK(result.latest[row.index].episodes == 100);
  std::size_t first_stage_only = 0;
  for (const auto& row : result.latest) first_stage_only += row.episodes == 4 ? 1 : 0;
  CHECK(first_stage_only == NoisySpace::count() - 4 * NoisySpace::classes);
  // Stage seeds differ, so a finalist's stage-2 mean is not its stage-1 mean.
  const auto& finalist = result.finalists().front();
  CHECK(finalist.mean_return != result.stages[1][0].mean_return);
}

TEST_CASE("staged evaluation rejects stages that cannot work", "[eval]") {
  NoisySpace space;
  auto options = one_class_per_octave();
  options.stages = {};
  CHECK_THROWS_WITH(eval::staged_evaluation(std::ref(space), 80, options),
                    Catch::Contains("no stages"));
  options.stages = {{0, 0}};
  CHECK_THROWS_WITH(eval::staged_evaluation(std::ref(space), 80, options),
                    Catch::Contains("episodes 0"));
  options.stages = {{2, 0}, {10, 0}};
  CHECK_THROWS_WITH(eval::staged_evaluation(std::ref(space), 80, options),
                    Catch::Contains("keeps 0"));
  options.stages = {{2, 0}, {10, 2}, {50, 3}};
  CHECK_THROWS_WITH(eval::staged_evaluation(std::ref(space), 80, options),
                    Catch::Contains("more than stage 1"));
  options.stages = {{2, 0}};
  options.classes_per_octave = 0.0;
  CHECK_THROWS_WITH(eval::staged_evaluation(std::ref(space), 80, options),
                    Catch::Contains("classes_per_octave"));
  const auto short_evaluator = [](const std::vector<std::size_t>&, int, std::uint64_t) {
    return ResultTable{};
  };
  CHECK_THROWS_WITH(eval::staged_evaluation(short_evaluator, 80, one_class_per_octave()),
                    Catch::Contains("returned 0 rows for 80"));
}

namespace {

ArchitectureResult hover_row(std::size_t index, Index params, double distance, double crash) {
  ArchitectureResult row;
  row.index = index;
  row.arch = std::string("a").append(std::to_string(index));
  row.params = params;
  row.mean_return = -distance;
  row.episodes = 100;
  row.metrics = {{"distance", distance}, {"crash", crash}};
  return row;
}

const std::vector<eval::MetricLimit> hover_limits{{"distance", 0.25}, {"crash", 0.05}};

}  // namespace

TEST_CASE("smallest_within picks the fewest-parameter architecture meeting every limit", "[eval]") {
  const ResultTable table{hover_row(0, 100, 0.30, 0.00),    // too far
                          hover_row(1, 150, 0.10, 0.06),    // crashes too often
                          hover_row(2, 400, 0.25, 0.05),    // exactly at both limits
                          hover_row(3, 300, 0.20, 0.00),    // the pick
                          hover_row(4, 300, 0.24, 0.00),    // same size, lower return
                          hover_row(5, 5000, 0.05, 0.00)};  // the best, but large
  CHECK(eval::smallest_within(table, hover_limits).index == 3);
  CHECK(eval::smallest_within(table, {{"distance", 0.10}}).index == 1);
  CHECK(eval::smallest_within(table, {{"distance", 0.06}}).index == 5);
}

TEST_CASE("smallest_within names the closest architecture when none qualifies", "[eval]") {
  const ResultTable table{hover_row(0, 100, 2.0, 0.5), hover_row(1, 900, 0.4, 0.0),
                          hover_row(2, 200, 0.3, 0.2)};
  CHECK_THROWS_WITH(
      eval::smallest_within(table, hover_limits),
      Catch::Contains("none of 3 architectures meets distance <= 0.25, crash <= 0.05") &&
          Catch::Contains("closest is a1 (900 params): distance 0.4, crash 0"));
  CHECK_THROWS_WITH(eval::smallest_within(table, {{"distance", 0.0}}),
                    Catch::Contains("limit 0 on 'distance'"));
  CHECK_THROWS_WITH(eval::smallest_within(table, {{"distance", INFINITY}}),
                    Catch::Contains("expected a finite value > 0"));
  CHECK_THROWS_WITH(eval::smallest_within(table, {{"height", 1.0}}),
                    Catch::Contains("no metric 'height'"));
}

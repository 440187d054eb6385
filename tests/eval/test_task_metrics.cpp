// The tasks' judging metrics on hand-made episodes: the hover error is the mean over exactly the
// last 5 s, the crash and fall flags come from the episode's last step.

#include <catch2/catch.hpp>
#include <nasrl/eval/task_metrics.hpp>
#include <vector>

using namespace nasrl;

namespace {

struct HoverInfo {
  double distance_to_goal = 0.0;
  bool crashed = false;
};

struct HoverEnv {  // what hover_metrics_of reads of an env type
  using Info = HoverInfo;
  static constexpr double control_dt = 0.01;
};

struct WalkInfo {
  bool fell = false;
  double x_distance = 0.0;
};

}  // namespace

TEST_CASE("hover_metrics averages the distance over the last 5 s and reads the crash at the end",
          "[eval][metrics]") {
  std::vector<HoverInfo> infos(600, HoverInfo{1.0, false});
  for (std::size_t t = 100; t < 600; ++t) infos[t].distance_to_goal = 2.0;  // the last 500 steps
  infos.back().crashed = true;
  const auto metrics = eval::hover_metrics(infos, 0.01);
  REQUIRE(metrics.at("distance_last_5s") == 2.0);
  REQUIRE(metrics.at("crash") == 1.0);
  REQUIRE(eval::hover_metrics_of<HoverEnv>(infos) == metrics);
  // At 200 Hz the last 5 s are 1000 steps: the whole episode.
  REQUIRE(eval::hover_metrics(infos, 0.005).at("distance_last_5s") == Approx(1100.0 / 600.0));
  const std::vector<HoverInfo> short_episode{{1.0, false}, {3.0, false}};
  REQUIRE(eval::hover_metrics(short_episode, 0.01).at("distance_last_5s") == 2.0);
  REQUIRE(eval::hover_metrics(short_episode, 0.01).at("crash") == 0.0);
}

TEST_CASE("walker_metrics reads the fall and the distance walked at the episode's end",
          "[eval][metrics]") {
  const std::vector<WalkInfo> walked{{false, 1.0}, {false, 12.5}};
  REQUIRE(eval::walker_metrics(walked).at("fall") == 0.0);
  REQUIRE(eval::walker_metrics(walked).at("x_distance") == 12.5);
  const std::vector<WalkInfo> fell{{false, 1.0}, {true, 2.0}};
  REQUIRE(eval::walker_metrics(fell).at("fall") == 1.0);
}

TEST_CASE("the task metrics refuse an empty episode and a bad control step, naming them",
          "[eval][metrics]") {
  const std::vector<HoverInfo> none;
  REQUIRE_THROWS_WITH(eval::hover_metrics(none, 0.01), Catch::Contains("no infos"));
  const std::vector<HoverInfo> one{{1.0, false}};
  REQUIRE_THROWS_WITH(eval::hover_metrics(one, 0.0), Catch::Contains("control_dt 0 s"));
  REQUIRE_THROWS_WITH(eval::walker_metrics(std::vector<WalkInfo>{}), Catch::Contains("no infos"));
}

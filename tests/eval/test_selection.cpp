#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <nasrl/eval/selection.hpp>
#include <string>
#include <vector>

using namespace nasrl;
using eval::ArchitectureResult;
using eval::Normalisation;
using eval::ResultTable;

namespace {

ArchitectureResult row(std::size_t index, std::string arch, Index params, double mean_return) {
  ArchitectureResult result;
  result.index = index;
  result.arch = std::move(arch);
  result.params = params;
  result.mean_return = mean_return;
  result.episodes = 3;
  return result;
}

// Returns 0..100, so min-max normalised returns are the returns / 100.
ResultTable hand_made_table(double offset = 0.0) {
  return {row(0, "4", 100, 10 + offset),     row(1, "8", 200, 50 + offset),
          row(2, "16", 400, 82 + offset),    row(3, "32", 800, 90 + offset),
          row(4, "64", 1600, 100 + offset),  row(5, "4-4", 200, 60 + offset),
          row(6, "128", 3200, 100 + offset), row(7, "256", 6400, 0 + offset)};
}

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

TEST_CASE("select_thresholds picks the fewest-parameter architecture reaching X % of the max",
          "[eval]") {
  // Min-max normalisation does not care where the returns lie: negative returns give the same.
  const double offset = GENERATE(0.0, -1000.0);
  INFO("returns offset by " << offset);
  const auto selection = eval::select_thresholds(hand_made_table(offset), {90, 80, 70, 60, 50, 10});
  CHECK(selection.max.index == 4);  // ties with index 6 on return, fewer parameters
  CHECK(selection.at(90).index == 3);
  CHECK(selection.at(80).index == 2);
  CHECK(selection.at(70).index == 2);
  CHECK(selection.at(60).index == 5);  // exactly 60 % counts
  CHECK(selection.at(50).index == 5);  // ties with index 1 on params, higher return
  CHECK(selection.at(10).index == 0);
  CHECK(selection.thresholds.at(80) == Approx(80 + offset));
  CHECK_THROWS_WITH(selection.at(75), Catch::Contains("75"));
}

TEST_CASE("select_thresholds with min-max uses the range of the table", "[eval]") {
  const ResultTable table = {row(0, "256", 1000, 100), row(1, "64", 500, 91), row(2, "8", 100, 89),
                             row(3, "4", 50, 40)};
  // Normalised: 1, 0.85, 0.8167, 0 -> only the max reaches 90 %.
  const auto min_max = eval::select_thresholds(table, {90, 80});
  CHECK(min_max.at(90).index == 0);
  CHECK(min_max.at(80).index == 2);
  // Raw ratio: 90 % of 100 is 90.
  const auto raw = eval::select_thresholds(table, {90, 80}, Normalisation::raw_ratio);
  CHECK(raw.at(90).index == 1);
  CHECK(raw.thresholds.at(90) == 90.0);
  CHECK(raw.at(80).index == 2);
}

TEST_CASE("select_thresholds with raw ratio on negative returns allows (100 - X) % worse",
          "[eval]") {
  const ResultTable table = {row(0, "256", 1000, -10), row(1, "64", 500, -10.5),
                             row(2, "8", 100, -11.5), row(3, "4", 50, -40)};
  const auto raw = eval::select_thresholds(table, {90, 80, 50}, Normalisation::raw_ratio);
  CHECK(raw.max.index == 0);
  CHECK(raw.thresholds.at(90) == -11.0);
  CHECK(raw.at(90).index == 1);
  CHECK(raw.thresholds.at(80) == -12.0);
  CHECK(raw.at(80).index == 2);
  CHECK(raw.at(50).index == 2);  // -15 needed; -40 is not enough
}

TEST_CASE("select_thresholds on a table of equal returns picks the smallest", "[eval]") {
  const ResultTable table = {row(0, "64", 1000, -3), row(1, "4", 50, -3), row(2, "8", 100, -3)};
  const auto selection = eval::select_thresholds(table, {90});
  CHECK(selection.max.index == 1);
  CHECK(selection.at(90).index == 1);
}

TEST_CASE("select_thresholds rejects bad input with a clear message", "[eval]") {
  CHECK_THROWS_WITH(eval::select_thresholds({}), Catch::Contains("empty table"));
  const ResultTable table = hand_made_table();
  CHECK_THROWS_WITH(eval::select_thresholds(table, {0}), Catch::Contains("percent 0"));
  CHECK_THROWS_WITH(eval::select_thresholds(table, {101}), Catch::Contains("percent 101"));
  ResultTable broken = table;
  broken[2].mean_return = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(eval::select_thresholds(broken),
                    Catch::Contains("16") && Catch::Contains("index 2"));
}

TEST_CASE("survival_curve counts the architectures reaching each return", "[eval]") {
  const ResultTable table = {row(0, "4", 10, 3), row(1, "8", 20, 0), row(2, "16", 40, 4),
                             row(3, "32", 80, 1), row(4, "64", 160, 2)};
  const auto curve = eval::survival_curve(table, 5);
  REQUIRE(curve.size() == 5);
  for (std::size_t k = 0; k < 5; ++k) {
    CHECK(curve[k].reward == static_cast<double>(k));
    CHECK(curve[k].architectures == 5 - k);
  }
  const ResultTable duplicates = {row(0, "4", 10, 0), row(1, "8", 20, 0), row(2, "16", 40, 4)};
  const auto steps = eval::survival_curve(duplicates, 3);
  CHECK(steps[0].architectures == 3);
  CHECK(steps[1].reward == 2.0);
  CHECK(steps[1].architectures == 1);
  CHECK(steps[2].architectures == 1);
  CHECK_THROWS_WITH(eval::survival_curve(table, 1), Catch::Contains("num_points 1"));
}

TEST_CASE("pareto_front keeps the rows no smaller architecture matches", "[eval]") {
  const ResultTable table = {row(0, "64", 800, 90),   row(1, "4", 100, 10),
                             row(2, "8", 200, 5),     row(3, "4-4", 200, 50),
                             row(4, "16", 400, 40),   row(5, "8-8", 800, 90),
                             row(6, "128", 1600, 90), row(7, "256", 3200, 95)};
  const auto front = eval::pareto_front(table);
  std::vector<std::size_t> indices;
  for (const auto& r : front) indices.push_back(r.index);
  CHECK(indices == std::vector<std::size_t>{1, 3, 0, 7});
}

TEST_CASE("write_csv writes the table with the union of metric columns", "[eval]") {
  ResultTable table = {row(0, "4", 100, -1.5), row(1, "8-8", 200, 2.25)};
  table[0].std_return = 0.5;
  table[0].metrics = {{"crash_rate", 0.25}, {"distance", 0.125}};
  table[1].metrics = {{"distance", 1.0}};
  const auto path = std::filesystem::temp_directory_path() / "nasrl_eval_table_test.csv";
  eval::write_csv(table, path);
  CHECK(read_text(path) ==
        "index,arch,params,mean_return,std_return,episodes,crash_rate,distance\n"
        "0,4,100,-1.5,0.5,3,0.25,0.125\n"
        "1,8-8,200,2.25,0,3,,1\n");
  const auto curve_path = std::filesystem::temp_directory_path() / "nasrl_eval_survival_test.csv";
  eval::write_csv(eval::survival_curve(table, 2), curve_path);
  CHECK(read_text(curve_path) == "reward,architectures\n-1.5,2\n2.25,1\n");
  std::filesystem::remove(path);
  std::filesystem::remove(curve_path);
  table[1].metrics = {{"a,b", 1.0}};
  CHECK_THROWS_WITH(eval::write_csv(table, path), Catch::Contains("'a,b'"));
}

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nasrl/eval/sparsity.hpp>
#include <sstream>
#include <string>
#include <vector>

using namespace nasrl;

TEST_CASE("SparsityRecorder records unit and layer sparsity of hand-made matrices",
          "[nn_sparse][metrics]") {
  eval::SparsityRecorder recorder({"h1", "h2"});
  Matrix<double> first(2, 4), second(1, 3);
  first << 1.0, 0.05, -0.5, 0.0,  // 0.05 and 0 below 0.1: 2/4
      0.0, 0.0, 0.0, 0.0;         // nothing considered: 1
  second << 2.0, -2.0, 0.1;       // 0.1 < 0.2: 1/3
  recorder.record(1000, {first, second});
  first(0, 1) = 0.5;  // now only the zero is below: 1/4
  recorder.record(2000, {first, second});

  REQUIRE(recorder.records().size() == 2);
  const auto& start = recorder.records().front();
  REQUIRE(start.env_steps == 1000);
  REQUIRE(start.unit_sparsity[0] == std::vector<double>{0.5, 1.0});
  REQUIRE(start.layer_sparsity[0] == Approx(0.75));
  REQUIRE(start.layer_sparsity[1] == Approx(1.0 / 3));
  REQUIRE(start.zero_fraction[0] == Approx(5.0 / 8));
  REQUIRE(start.zero_fraction[1] == 0.0);
  REQUIRE(recorder.records().back().layer_sparsity[0] == Approx((0.25 + 1.0) / 2));

  const auto path = std::filesystem::temp_directory_path() / "nasrl_sparsity_recorder_test.csv";
  recorder.write_csv(path);
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  REQUIRE(text.str() == recorder.csv());
  std::istringstream lines(text.str());
  std::string header, row1, row2;
  std::getline(lines, header);
  std::getline(lines, row1);
  std::getline(lines, row2);
  REQUIRE(header == "env_steps,h1_sparsity,h1_zero_fraction,h2_sparsity,h2_zero_fraction");
  REQUIRE(row1 == "1000,0.75,0.625,0.3333333333,0");
  REQUIRE(row2 == "2000,0.625,0.625,0.3333333333,0");
  std::filesystem::remove(path);
}

TEST_CASE("SparsityRecorder rejects wrong layer counts, bad names and time going back",
          "[nn_sparse][metrics]") {
  REQUIRE_THROWS_WITH(eval::SparsityRecorder({}), Catch::Contains("no layer names"));
  REQUIRE_THROWS_WITH(eval::SparsityRecorder({"a,b"}), Catch::Contains("layer name 'a,b'"));
  eval::SparsityRecorder recorder({"h1"});
  const Matrix<double> w = Matrix<double>::Ones(2, 2);
  REQUIRE_THROWS_WITH(recorder.record(0, {w, w}),
                      Catch::Contains("2 weight matrices, expected one per layer (1)"));
  recorder.record(10, {w});
  REQUIRE_THROWS_WITH(recorder.record(5, {w}), Catch::Contains("env_steps 5 after 10"));
}

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "nasrl/core/csv_rows.hpp"

namespace fs = std::filesystem;

namespace {
fs::path fresh_file(const std::string& name, const std::string& text) {
  const fs::path path = fs::temp_directory_path() / ("nasrl_csv_rows_" + name);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
  return path;
}

std::string contents(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
}  // namespace

TEST_CASE("keep_csv_rows_up_to keeps the header and the rows up to the bound", "[csv_rows]") {
  const fs::path path = fresh_file("cut", "iteration,x\n1,0.5\n2,0.25\n3,0.125\n");
  nasrl::core::keep_csv_rows_up_to(path, 2);
  CHECK(contents(path) == "iteration,x\n1,0.5\n2,0.25\n");
  nasrl::core::keep_csv_rows_up_to(path, 0);
  CHECK(contents(path) == "iteration,x\n");
  fs::remove(path);
}

TEST_CASE("a row without its newline was torn while appended and is left out", "[csv_rows]") {
  // "1" is all a kill left of row 12: as a number it would pass the bound.
  const fs::path path = fresh_file("torn", "iteration,x\n10,0.5\n11,0.25\n1");
  CHECK(nasrl::core::csv_rows_up_to(path, 11) == "10,0.5\n11,0.25\n");
  fs::remove(path);
}

TEST_CASE("a missing or empty CSV stays as it is", "[csv_rows]") {
  const fs::path missing = fs::temp_directory_path() / "nasrl_csv_rows_missing";
  fs::remove(missing);
  nasrl::core::keep_csv_rows_up_to(missing, 5);
  CHECK_FALSE(fs::exists(missing));
  const fs::path empty = fresh_file("empty", "");
  nasrl::core::keep_csv_rows_up_to(empty, 5);
  CHECK(contents(empty).empty());
  fs::remove(empty);
}

TEST_CASE("a row whose first column is not a count is named", "[csv_rows]") {
  const fs::path path = fresh_file("bad", "iteration,x\n1,0.5\nabc,0.25\n");
  REQUIRE_THROWS_WITH(nasrl::core::keep_csv_rows_up_to(path, 5),
                      Catch::Contains("line 3") && Catch::Contains("'abc'") &&
                          Catch::Contains("expected an iteration or env-step count"));
  CHECK(contents(path) == "iteration,x\n1,0.5\nabc,0.25\n");
  fs::remove(path);
}

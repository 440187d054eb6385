#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "nasrl/core/atomic_file.hpp"

namespace fs = std::filesystem;

namespace {
fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("nasrl_atomic_file_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string contents(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
}  // namespace

TEST_CASE("write_file_atomically replaces the file whole and leaves no temporary",
          "[atomic_file]") {
  const fs::path dir = fresh_dir("replace");
  const fs::path path = dir / "rows.csv";
  nasrl::core::write_file_atomically(path, "a,b\n1,2\n3,4\n", "test");
  nasrl::core::write_file_atomically(path, std::string("x\0y\n", 4), "test");
  CHECK(contents(path) == std::string("x\0y\n", 4));
  CHECK_FALSE(fs::exists(dir / "rows.csv.tmp"));
  nasrl::core::write_file_atomically(path, "", "test", ".part7");
  CHECK(contents(path).empty());
  CHECK_FALSE(fs::exists(dir / "rows.csv.part7"));
  fs::remove_all(dir);
}

TEST_CASE("a failed atomic write names the temporary and leaves the old file as it was",
          "[atomic_file]") {
  const fs::path dir = fresh_dir("failed");
  const fs::path path = dir / "rows.csv";
  nasrl::core::write_file_atomically(path, "kept\n", "test");
  // A directory where the temporary goes: opening it fails before the target is touched.
  fs::create_directories(dir / "rows.csv.tmp");
  REQUIRE_THROWS_WITH(nasrl::core::write_file_atomically(path, "lost\n", "save_rows"),
                      Catch::Contains("save_rows: cannot open") && Catch::Contains("rows.csv.tmp"));
  CHECK(contents(path) == "kept\n");
  // A directory at the target: the rename fails, and the message says so.
  const fs::path target_dir = dir / "table";
  fs::create_directories(target_dir / "inside");
  REQUIRE_THROWS_WITH(nasrl::core::write_file_atomically(target_dir, "x", "save_rows"),
                      Catch::Contains("renaming") && Catch::Contains("table"));
  CHECK(fs::exists(target_dir / "inside"));
  fs::remove_all(dir);
}

#include <Eigen/QR>
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nasrl/core/checkpoint.hpp>
#include <nasrl/core/init.hpp>
#include <utility>

using nasrl::Index;
using nasrl::Matrix;
using nasrl::core::Rng;

TEST_CASE("orthogonal init gives orthonormal columns (tall) or rows (wide), scaled by gain",
          "[init]") {
  Rng rng{1};
  Matrix<double> tall(64, 18), wide(4, 64);
  nasrl::core::init_orthogonal(tall, rng, 1.0);
  nasrl::core::init_orthogonal(wide, rng, 2.0);
  REQUIRE((tall.transpose() * tall - Matrix<double>::Identity(18, 18)).norm() < 1e-10);
  REQUIRE((wide * wide.transpose() - 4.0 * Matrix<double>::Identity(4, 4)).norm() < 1e-10);
}

TEST_CASE("orthogonal init's Q is the QR factor whose R has a positive diagonal", "[init]") {
  // The reference (PyTorch's orthogonal_): Householder QR, columns flipped where R(j, j) < 0.
  for (const auto& [rows, cols] : {std::pair<Index, Index>{40, 12}, {64, 64}, {256, 3}}) {
    Rng rng{3};
    Matrix<double> a(rows, cols);
    for (Index k = 0; k < a.size(); ++k) a.data()[k] = rng.normal();
    const Eigen::HouseholderQR<Matrix<double>> qr(a);
    Matrix<double> expected = qr.householderQ() * Matrix<double>::Identity(rows, cols);
    for (Index j = 0; j < cols; ++j)
      if (qr.matrixQR()(j, j) < 0) expected.col(j) = -expected.col(j);
    INFO(rows << "x" << cols);
    REQUIRE((nasrl::core::orthonormal_columns(a) - expected).norm() < 1e-10);
  }
}

TEST_CASE("fan-in uniform stays inside 1/sqrt(fan_in)", "[init]") {
  Rng rng{2};
  Matrix<float> w(32, 16);
  nasrl::core::init_fan_in_uniform(w, rng, 16);
  REQUIRE(w.cwiseAbs().maxCoeff() <= 0.25f);
  REQUIRE(w.cwiseAbs().maxCoeff() > 0.2f);
}

TEST_CASE("same seed gives the same bits", "[init]") {
  Rng a{3}, b{3};
  Matrix<float> wa(16, 16), wb(16, 16);
  nasrl::core::init_orthogonal(wa, a, 1.0);
  nasrl::core::init_orthogonal(wb, b, 1.0);
  REQUIRE(wa == wb);
}

namespace {
std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("nasrl_test_" + name);
}
}  // namespace

TEST_CASE("checkpoint round trip restores matrices, integers and RNG state", "[checkpoint]") {
  const auto path = temp_path("roundtrip.ckpt");
  Matrix<float> w = Matrix<float>::Random(3, 5);
  Rng rng{11};
  rng.next_u64();
  nasrl::core::CheckpointWriter writer;
  writer.add_matrix("w", w);
  writer.add_int("iteration", 42);
  writer.add_rng("rng", rng);
  writer.write(path);

  nasrl::core::CheckpointReader reader(path);
  Matrix<float> loaded(3, 5);
  reader.read_matrix("w", loaded);
  REQUIRE(loaded == w);
  REQUIRE(reader.read_int("iteration") == 42);
  Rng restored{0};
  reader.read_rng("rng", restored);
  REQUIRE(restored == rng);
  Matrix<float> wrong(5, 3);
  REQUIRE_THROWS_WITH(reader.read_matrix("w", wrong), Catch::Contains("shape 3x5, expected 5x3"));
  Matrix<double> wrong_type(3, 5);
  REQUIRE_THROWS_WITH(reader.read_matrix("w", wrong_type), Catch::Contains("scalar type"));
  REQUIRE_THROWS_WITH(reader.read_int("missing"), Catch::Contains("no record named 'missing'"));
  std::filesystem::remove(path);
}

TEST_CASE("truncated or corrupted checkpoints are refused", "[checkpoint]") {
  const auto path = temp_path("corrupt.ckpt");
  nasrl::core::CheckpointWriter writer;
  writer.add_matrix("w", Matrix<double>::Ones(4, 4));
  writer.write(path);
  const auto size = std::filesystem::file_size(path);

  std::filesystem::resize_file(path, size - 3);
  REQUIRE_THROWS_WITH(nasrl::core::CheckpointReader(path), Catch::Contains("truncated"));

  writer.write(path);
  {
    std::fstream file(path, std::ios::in | std::ios::out | std::ios::binary);
    file.seekp(static_cast<std::streamoff>(size - 5));
    file.put('\x7f');
  }
  REQUIRE_THROWS_WITH(nasrl::core::CheckpointReader(path), Catch::Contains("checksum mismatch"));

  {
    std::ofstream file(path, std::ios::binary | std::ios::trunc);
    file << "definitely not a checkpoint, but long enough for a header";
  }
  REQUIRE_THROWS_WITH(nasrl::core::CheckpointReader(path), Catch::Contains("bad magic"));
  std::filesystem::remove(path);
}

TEST_CASE("a failed write leaves the previous checkpoint intact", "[checkpoint]") {
  const auto dir = temp_path("readonly_dir");
  std::filesystem::create_directories(dir);
  const auto path = dir / "run.ckpt";
  nasrl::core::CheckpointWriter first;
  first.add_int("iteration", 1);
  first.write(path);
  nasrl::core::CheckpointWriter second;
  second.add_int("iteration", 2);
  // A directory where the temp file should go makes the write fail before the rename.
  std::filesystem::create_directories(dir / "run.ckpt.tmp");
  REQUIRE_THROWS_AS(second.write(path), nasrl::Error);
  REQUIRE(nasrl::core::CheckpointReader(path).read_int("iteration") == 1);
  std::filesystem::remove_all(dir);
}

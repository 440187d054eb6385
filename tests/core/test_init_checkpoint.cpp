#include <Eigen/QR>
#include <catch2/catch.hpp>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nasrl/core/checkpoint.hpp>
#include <nasrl/core/init.hpp>
#include <string>
#include <utility>
#include <vector>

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

namespace {
// A checkpoint image with a valid header (size, checksum) around a hand-written record table.
struct PayloadBuilder {
  std::vector<unsigned char> payload;
  template <class T>
  PayloadBuilder& put(T value) {
    const auto* bytes = reinterpret_cast<const unsigned char*>(&value);
    payload.insert(payload.end(), bytes, bytes + sizeof(T));
    return *this;
  }
  PayloadBuilder& name(const std::string& text) {
    put(static_cast<std::uint32_t>(text.size()));
    payload.insert(payload.end(), text.begin(), text.end());
    return *this;
  }
  // type, rows, cols, byte count, then that many zero bytes (or `data_bytes` of them).
  PayloadBuilder& record(const std::string& record_name, std::uint32_t type, std::int64_t rows,
                         std::int64_t cols, std::uint64_t nbytes, std::size_t data_bytes) {
    name(record_name).put(type).put(rows).put(cols).put(nbytes);
    payload.resize(payload.size() + data_bytes);
    return *this;
  }
  [[nodiscard]] std::vector<unsigned char> image() const {
    std::vector<unsigned char> image(nasrl::core::checkpoint_header_bytes);
    std::memcpy(image.data(), nasrl::core::checkpoint_magic, 8);
    std::memcpy(image.data() + 8, &nasrl::core::checkpoint_version, 4);
    const std::uint64_t size = payload.size();
    const std::uint64_t checksum = nasrl::core::fnv1a64(payload.data(), payload.size());
    std::memcpy(image.data() + 12, &size, 8);
    std::memcpy(image.data() + 20, &checksum, 8);
    image.insert(image.end(), payload.begin(), payload.end());
    return image;
  }
};

void require_refused(const PayloadBuilder& builder, const std::string& message) {
  REQUIRE_THROWS_WITH(nasrl::core::CheckpointReader(builder.image(), "lying.ckpt"),
                      Catch::Contains("checkpoint 'lying.ckpt'") && Catch::Contains(message));
}
}  // namespace

TEST_CASE("a checkpoint whose sizes lie is refused before anything is allocated", "[checkpoint]") {
  // A 4 GiB name claimed by a ~40-byte file.
  require_refused(PayloadBuilder{}.put(std::uint32_t{0xffffffff}).put(std::uint64_t{0}),
                  "record name of 4294967295 bytes");
  // A byte count that wraps offset + nbytes around 2^64.
  require_refused(PayloadBuilder{}.record("w", 1, 1, 1, ~std::uint64_t{0} - 3, 4),
                  "record 'w' claims 18446744073709551612 bytes, only 4 are left");
  // Shapes that do not match the bytes, including ones whose product overflows.
  require_refused(PayloadBuilder{}.record("w", 1, 2, 2, 8, 8), "record 'w' has shape 2x2");
  require_refused(PayloadBuilder{}.record("w", 2, std::int64_t{1} << 62, 4, 8, 8), "do not match");
  require_refused(PayloadBuilder{}.record("w", 1, -1, -4, 16, 16), "has shape -1x-4");
  require_refused(PayloadBuilder{}.record("w", 2, 0, std::int64_t{1} << 40, 0, 0),
                  "has shape 0x1099511627776");
  require_refused(PayloadBuilder{}.record("s", 4, 3, 2, 3, 3), "record 's' has shape 3x2");
  require_refused(PayloadBuilder{}.record("w", 9, 1, 1, 4, 4), "record 'w' has type 9");
  require_refused(PayloadBuilder{}.record("w", 1, 1, 1, 4, 4).put(std::uint32_t{2}),
                  "record name of 2 bytes at payload offset 41");
  require_refused(PayloadBuilder{}.name("w").put(std::uint32_t{1}), "truncated in the shape");
  require_refused(PayloadBuilder{}.record("", 3, 1, 1, 8, 8), "record name of 0 bytes");
}

TEST_CASE("a version 1 checkpoint is refused naming both versions and what changed",
          "[checkpoint]") {
  auto image = PayloadBuilder{}.record("n", 3, 1, 1, 8, 8).image();
  const std::uint32_t old_version = 1;
  std::memcpy(image.data() + 8, &old_version, 4);
  REQUIRE_THROWS_WITH(nasrl::core::CheckpointReader(image, "old.ckpt"),
                      Catch::Contains("checkpoint 'old.ckpt': format version 1, expected 2") &&
                          Catch::Contains("Adam moments"));
}

TEST_CASE("a checkpoint with a record name twice is refused", "[checkpoint]") {
  require_refused(PayloadBuilder{}.record("n", 3, 1, 1, 8, 8).record("n", 3, 1, 1, 8, 8),
                  "record 'n' appears twice");
}

TEST_CASE("a directory given as a checkpoint gets a nasrl::Error", "[checkpoint]") {
  const auto dir = temp_path("checkpoint_is_a_dir");
  std::filesystem::create_directories(dir);
  REQUIRE_THROWS_WITH(nasrl::core::CheckpointReader(dir),
                      Catch::Contains("is a directory, expected a checkpoint file"));
  REQUIRE_THROWS_WITH(nasrl::core::CheckpointReader(dir / "absent.ckpt"),
                      Catch::Contains("cannot open for reading"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a reader holds what the writer wrote, records in file order", "[checkpoint]") {
  nasrl::core::CheckpointWriter writer;
  writer.add_int("b", 2);
  writer.add_matrix("a", Matrix<float>::Constant(2, 3, 0.5f));
  writer.add_bytes("c", "xyz");
  const nasrl::core::CheckpointReader reader(writer.image(), "memory");
  REQUIRE(reader.record_names() == std::vector<std::string>{"b", "a", "c"});
  REQUIRE(reader.record("a").rows == 2);
  REQUIRE(reader.record("a").data.size() == 24);
  nasrl::core::CheckpointWriter copy;
  for (const auto& name : reader.record_names()) {
    const auto record = reader.record(name);
    copy.add_raw(name, record.type, record.rows, record.cols, record.data);
  }
  REQUIRE(copy.image() == writer.image());
}

TEST_CASE("load_or_restore puts the saved state back when a load throws", "[checkpoint]") {
  Matrix<double> state = Matrix<double>::Constant(2, 2, 1.0);
  auto save = [&](nasrl::core::CheckpointWriter& writer) { writer.add_matrix("s", state); };
  auto restore = [&](const nasrl::core::CheckpointReader& reader) {
    reader.read_matrix("s", state);
  };
  REQUIRE_THROWS_WITH(nasrl::core::load_or_restore(
                          save,
                          [&] {
                            state.setConstant(7.0);
                            nasrl::core::fail("half-way");
                          },
                          restore),
                      "half-way");
  REQUIRE(state == Matrix<double>::Constant(2, 2, 1.0));
  nasrl::core::load_or_restore(
      save, [&] { state.setConstant(3.0); }, restore);
  REQUIRE(state == Matrix<double>::Constant(2, 2, 3.0));
}

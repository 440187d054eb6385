#pragma once
// Checkpoint files: a header (magic, format version, payload size, FNV-1a checksum) followed by
// named records (matrices with their shapes, integers, byte strings). Writes go to a temporary
// file that is renamed over the target, so a crash never leaves a half-written checkpoint and an
// older checkpoint at the same path stays intact until the new one is complete. A truncated,
// corrupted or inconsistent file is refused with a message saying what is wrong.

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "nasrl/core/atomic_file.hpp"
#include "nasrl/core/error.hpp"
#include "nasrl/core/param.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/core/types.hpp"

namespace nasrl::core {

inline constexpr char checkpoint_magic[8] = {'N', 'A', 'S', 'R', 'L', 'C', 'K', 'P'};
// 2: Adam moments are the optimiser's records (adam/moments/...), no longer one pair per
// parameter beside its value (version 1).
inline constexpr std::uint32_t checkpoint_version = 2;
inline constexpr std::size_t checkpoint_header_bytes = 28;  // magic, version, size, checksum
inline constexpr std::size_t checkpoint_max_name_bytes = 4096;

inline std::uint64_t fnv1a64(const unsigned char* data, std::size_t size) {
  std::uint64_t hash = 0xcbf29ce484222325ULL;
  for (std::size_t i = 0; i < size; ++i) {
    hash ^= data[i];
    hash *= 0x100000001b3ULL;
  }
  return hash;
}

enum class RecordType : std::uint32_t { f32 = 1, f64 = 2, i64 = 3, bytes = 4 };

template <class Scalar>
constexpr RecordType record_type_of() {
  if constexpr (std::is_same_v<Scalar, float>) return RecordType::f32;
  if constexpr (std::is_same_v<Scalar, double>) return RecordType::f64;
  if constexpr (std::is_same_v<Scalar, std::int64_t>) return RecordType::i64;
}

class CheckpointWriter {
 public:
  template <class Derived>
  void add_matrix(const std::string& name, const Eigen::MatrixBase<Derived>& matrix) {
    using S = typename Derived::Scalar;
    const Matrix<S> plain = matrix;  // column-major contiguous copy
    add_record(name, record_type_of<S>(), plain.rows(), plain.cols(), plain.data(),
               static_cast<std::size_t>(plain.size()) * sizeof(S));
  }

  void add_int(const std::string& name, std::int64_t value) {
    add_record(name, RecordType::i64, 1, 1, &value, sizeof(value));
  }

  void add_bytes(const std::string& name, std::string_view bytes) {
    add_record(name, RecordType::bytes, static_cast<Index>(bytes.size()), 1, bytes.data(),
               bytes.size());
  }

  void add_rng(const std::string& name, const Rng& rng) {
    const auto& state = rng.state();
    add_record(name, RecordType::bytes, static_cast<Index>(sizeof(state)), 1, state.data(),
               sizeof(state));
  }

  // The value of every parameter, named prefix/0/value, prefix/1/value, ... in visit order
  // (optimisers save their own state).
  template <class Model>
  void add_params(const std::string& prefix, Model& model) {
    int index = 0;
    model.visit_params([&](auto& param) {
      const std::string base = prefix + "/" + std::to_string(index++);
      add_matrix(base + "/value", param.value);
    });
  }

  // Copies a record as stored (tools that edit checkpoints, tests that corrupt them).
  void add_raw(const std::string& name, RecordType type, std::int64_t rows, std::int64_t cols,
               std::span<const unsigned char> data) {
    add_record(name, type, rows, cols, data.data(), data.size());
  }

  // The file as write() stores it: header, then the records.
  [[nodiscard]] std::vector<unsigned char> image() const {
    std::vector<unsigned char> image(checkpoint_header_bytes + payload_.size());
    std::memcpy(image.data(), checkpoint_magic, 8);
    std::memcpy(image.data() + 8, &checkpoint_version, 4);
    const std::uint64_t size = payload_.size();
    const std::uint64_t checksum = fnv1a64(payload_.data(), payload_.size());
    std::memcpy(image.data() + 12, &size, 8);
    std::memcpy(image.data() + 20, &checksum, 8);
    if (!payload_.empty())
      std::memcpy(image.data() + checkpoint_header_bytes, payload_.data(), payload_.size());
    return image;
  }

  // Atomically (core/atomic_file.hpp): an older checkpoint at `path` survives a failed write.
  void write(const std::filesystem::path& path) const {
    const std::vector<unsigned char> bytes = image();
    write_file_atomically(
        path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()),
        "checkpoint");
  }

 private:
  template <class T>
  void append(const T& value) {
    const auto* bytes = reinterpret_cast<const unsigned char*>(&value);
    payload_.insert(payload_.end(), bytes, bytes + sizeof(T));
  }

  void add_record(const std::string& name, RecordType type, std::int64_t rows, std::int64_t cols,
                  const void* data, std::size_t nbytes) {
    require(!names_.contains(name), "checkpoint: record '", name, "' written twice");
    require(!name.empty() && name.size() <= checkpoint_max_name_bytes,
            "checkpoint: record name of ", name.size(), " bytes, expected 1..",
            checkpoint_max_name_bytes);
    names_[name] = true;
    append(static_cast<std::uint32_t>(name.size()));
    payload_.insert(payload_.end(), name.begin(), name.end());
    append(static_cast<std::uint32_t>(type));
    append(static_cast<std::int64_t>(rows));
    append(static_cast<std::int64_t>(cols));
    append(static_cast<std::uint64_t>(nbytes));
    const auto* bytes = static_cast<const unsigned char*>(data);
    payload_.insert(payload_.end(), bytes, bytes + nbytes);
  }

  std::vector<unsigned char> payload_;
  std::map<std::string, bool> names_;
};

// One record as stored: its type, shape and bytes (a view into the reader's file image).
struct RecordView {
  RecordType type{};
  std::int64_t rows = 0;
  std::int64_t cols = 0;
  std::span<const unsigned char> data;
};

// Reads a checkpoint file, or a file image held in memory. Everything the file claims (payload
// size, name lengths, record sizes and shapes) is checked against what it holds before anything
// is allocated or copied, so a hostile file costs at most its own size in memory.
class CheckpointReader {
 public:
  explicit CheckpointReader(const std::filesystem::path& path)
      : CheckpointReader(read_file(path), path.string()) {}

  // `source` names the image in error messages (e.g. a file name, or "the state before loading").
  CheckpointReader(std::vector<unsigned char> image, std::string source)
      : source_(std::move(source)), image_(std::move(image)) {
    require(image_.size() >= header_size, "checkpoint '", source_, "': truncated, ", image_.size(),
            " bytes is shorter than the ", header_size, "-byte header");
    require(std::memcmp(image_.data(), checkpoint_magic, 8) == 0, "checkpoint '", source_,
            "': bad magic, not a nasrl checkpoint");
    std::uint32_t version = 0;
    std::uint64_t size = 0;
    std::uint64_t checksum = 0;
    std::memcpy(&version, image_.data() + 8, 4);
    std::memcpy(&size, image_.data() + 12, 8);
    std::memcpy(&checksum, image_.data() + 20, 8);
    require(version == checkpoint_version, "checkpoint '", source_, "': format version ", version,
            ", expected ", checkpoint_version,
            version == 1 ? " (version 1 stored Adam moments with every parameter; nasrl 0.x does "
                           "not convert it: train again, or export the policy with the nasrl "
                           "that wrote it)"
                         : "");
    require(image_.size() - header_size == size, "checkpoint '", source_,
            "': truncated or padded, payload is ", image_.size() - header_size,
            " bytes, header says ", size);
    require(fnv1a64(image_.data() + header_size, size) == checksum, "checkpoint '", source_,
            "': checksum mismatch, the file is corrupted");
    parse();
  }

  [[nodiscard]] bool contains(const std::string& name) const { return records_.contains(name); }
  [[nodiscard]] const std::string& source() const { return source_; }
  // Record names in file order.
  [[nodiscard]] const std::vector<std::string>& record_names() const { return order_; }
  [[nodiscard]] RecordView record(const std::string& name) const {
    const Record& r = find(name);
    return {r.type, r.rows, r.cols, {image_.data() + r.offset, r.size}};
  }

  // Checks that a record holds a matrix of `out`'s scalar type and shape, without reading it.
  template <class Derived>
  void check_matrix(const std::string& name, const Eigen::PlainObjectBase<Derived>& out) const {
    using S = typename Derived::Scalar;
    const Record& record = find(name);
    require(record.type == record_type_of<S>(), "checkpoint '", source_, "': record '", name,
            "' has scalar type ", static_cast<int>(record.type), ", expected ",
            static_cast<int>(record_type_of<S>()));
    require(record.rows == out.rows() && record.cols == out.cols(), "checkpoint '", source_,
            "': record '", name, "' has shape ", record.rows, "x", record.cols, ", expected ",
            out.rows(), "x", out.cols());
  }

  // Reads a matrix and checks its scalar type and shape against `out` (a fixed-size or
  // already-sized dynamic matrix).
  template <class Derived>
  void read_matrix(const std::string& name, Eigen::PlainObjectBase<Derived>& out) const {
    check_matrix(name, out);
    const Record& record = find(name);
    if (out.size() != 0)  // an empty matrix has no data pointer to copy to
      std::memcpy(out.data(), image_.data() + record.offset, record.size);
  }

  [[nodiscard]] std::int64_t read_int(const std::string& name) const {
    const Record& record = find(name);
    require(record.type == RecordType::i64 && record.size == 8, "checkpoint '", source_,
            "': record '", name, "' is not an integer");
    std::int64_t value = 0;
    std::memcpy(&value, image_.data() + record.offset, 8);
    return value;
  }

  [[nodiscard]] std::string read_bytes(const std::string& name) const {
    const Record& record = find(name);
    require(record.type == RecordType::bytes, "checkpoint '", source_, "': record '", name,
            "' is not a byte string");
    const auto* begin = image_.data() + record.offset;
    return {begin, begin + record.size};
  }

  void read_rng(const std::string& name, Rng& rng) const {
    const std::string bytes = read_bytes(name);
    Rng::State state{};
    require(bytes.size() == sizeof(state), "checkpoint '", source_, "': record '", name, "' has ",
            bytes.size(), " bytes, expected an Rng state of ", sizeof(state));
    std::memcpy(state.data(), bytes.data(), sizeof(state));
    rng.set_state(state);
  }

  // Counterpart of CheckpointWriter::add_params. Every record is checked against the model's
  // shapes before the first is copied, so a refused file leaves the model as it was.
  template <class Model>
  void read_params(const std::string& prefix, Model& model) const {
    int count = 0;
    model.visit_params([&](auto& param) {
      const std::string base = prefix + "/" + std::to_string(count++);
      check_matrix(base + "/value", param.value);
    });
    require(!contains(prefix + "/" + std::to_string(count) + "/value"), "checkpoint '", source_,
            "': '", prefix, "' holds more than the ", count, " parameters of this model");
    int index = 0;
    model.visit_params([&](auto& param) {
      const std::string base = prefix + "/" + std::to_string(index++);
      read_matrix(base + "/value", param.value);
    });
  }

 private:
  static constexpr std::size_t header_size = checkpoint_header_bytes;
  static constexpr std::uint64_t max_empty_extent = std::uint64_t{1} << 31;  // of a 0 x n matrix

  struct Record {
    RecordType type{};
    std::int64_t rows = 0;
    std::int64_t cols = 0;
    std::size_t offset = 0;  // into image_
    std::size_t size = 0;
  };

  static std::vector<unsigned char> read_file(const std::filesystem::path& path) {
    std::error_code error;
    const bool directory = std::filesystem::is_directory(path, error);
    require(!directory, "checkpoint '", path.string(),
            "': is a directory, expected a checkpoint file");
    std::ifstream in(path, std::ios::binary);
    require(static_cast<bool>(in), "checkpoint '", path.string(), "': cannot open for reading");
    std::vector<unsigned char> image;
    char buffer[1 << 16];
    while (in.read(buffer, sizeof(buffer)) || in.gcount() > 0)
      image.insert(image.end(), buffer, buffer + in.gcount());
    require(in.eof(), "checkpoint '", path.string(), "': reading failed");
    return image;
  }

  const Record& find(const std::string& name) const {
    const auto it = records_.find(name);
    require(it != records_.end(), "checkpoint '", source_, "': no record named '", name, "'");
    return it->second;
  }

  static std::size_t element_size(RecordType type) {
    return type == RecordType::f32 ? 4 : type == RecordType::bytes ? 1 : 8;
  }

  // Walks the record table; every size is compared with the bytes that remain (no sum that can
  // overflow) before it is used.
  void parse() {
    const unsigned char* data = image_.data() + header_size;
    const std::size_t size = image_.size() - header_size;
    std::size_t offset = 0;
    auto take = [&](void* out, std::size_t n, const char* what, const std::string& name) {
      require(n <= size - offset, "checkpoint '", source_, "': the record table is truncated in ",
              what, name.empty() ? "" : " of record '", name, name.empty() ? "" : "'",
              " at payload offset ", offset);
      std::memcpy(out, data + offset, n);
      offset += n;
    };
    while (offset < size) {
      std::uint32_t name_size = 0;
      take(&name_size, 4, "a name length", "");
      require(name_size > 0 && name_size <= checkpoint_max_name_bytes && name_size <= size - offset,
              "checkpoint '", source_, "': record name of ", name_size, " bytes at payload offset ",
              offset, ", expected 1..", checkpoint_max_name_bytes, " within the ", size - offset,
              " bytes left");
      std::string name(name_size, '\0');
      take(name.data(), name_size, "the name", "");
      require(!records_.contains(name), "checkpoint '", source_, "': record '", name,
              "' appears twice");
      Record record;
      std::uint32_t type = 0;
      std::uint64_t nbytes = 0;
      take(&type, 4, "the type", name);
      take(&record.rows, 8, "the shape", name);
      take(&record.cols, 8, "the shape", name);
      take(&nbytes, 8, "the size", name);
      require(type >= 1 && type <= 4, "checkpoint '", source_, "': record '", name, "' has type ",
              type, ", expected 1 (f32), 2 (f64), 3 (i64) or 4 (bytes)");
      record.type = static_cast<RecordType>(type);
      require(nbytes <= size - offset, "checkpoint '", source_, "': record '", name, "' claims ",
              nbytes, " bytes, only ", size - offset, " are left");
      require(record.rows >= 0 && record.cols >= 0 && shape_fits(record, nbytes), "checkpoint '",
              source_, "': record '", name, "' has shape ", record.rows, "x", record.cols, " and ",
              nbytes, " bytes, which do not match");
      record.offset = header_size + offset;
      record.size = static_cast<std::size_t>(nbytes);
      offset += record.size;
      order_.push_back(name);
      records_.emplace(std::move(name), record);
    }
  }

  // rows * cols * element size == nbytes without forming a product that can overflow; byte
  // strings are nbytes x 1.
  static bool shape_fits(const Record& record, std::uint64_t nbytes) {
    if (record.type == RecordType::bytes)
      return record.cols == 1 && static_cast<std::uint64_t>(record.rows) == nbytes;
    const std::uint64_t element = element_size(record.type);
    const auto rows = static_cast<std::uint64_t>(record.rows);
    const auto cols = static_cast<std::uint64_t>(record.cols);
    if (rows == 0 || cols == 0) return nbytes == 0 && std::max(rows, cols) <= max_empty_extent;
    if (nbytes % element != 0) return false;
    const std::uint64_t elements = nbytes / element;
    return elements % rows == 0 && elements / rows == cols;
  }

  std::string source_;
  std::vector<unsigned char> image_;
  std::map<std::string, Record> records_;
  std::vector<std::string> order_;
};

// Makes a load all-or-nothing: `save(writer)` records the object's state in memory, then
// `load()` runs; if it throws, `restore(reader)` puts the recorded state back before the error
// goes on. For objects made of parts that each load in turn (a trainer, a set of environments).
template <class Save, class Load, class Restore>
void load_or_restore(Save&& save, Load&& load, Restore&& restore) {
  CheckpointWriter before;
  save(before);
  try {
    load();
  } catch (...) {
    restore(CheckpointReader(before.image(), "the state before loading"));
    throw;
  }
}

}  // namespace nasrl::core

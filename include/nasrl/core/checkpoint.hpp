#pragma once
// Checkpoint files: a header (magic, format version, payload size, FNV-1a checksum) followed by
// named records (matrices with their shapes, integers, byte strings). Writes go to a temporary
// file that is renamed over the target, so a crash never leaves a half-written checkpoint and an
// older checkpoint at the same path stays intact until the new one is complete. A truncated or
// corrupted file is refused with a message saying what is wrong.

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "nasrl/core/error.hpp"
#include "nasrl/core/param.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/core/types.hpp"

namespace nasrl::core {

inline constexpr char checkpoint_magic[8] = {'N', 'A', 'S', 'R', 'L', 'C', 'K', 'P'};
inline constexpr std::uint32_t checkpoint_version = 1;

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

  // value and Adam moments of every parameter, named prefix/0, prefix/1, ... in visit order.
  template <class Model>
  void add_params(const std::string& prefix, Model& model) {
    int index = 0;
    model.visit_params([&](auto& param) {
      const std::string base = prefix + "/" + std::to_string(index++);
      add_matrix(base + "/value", param.value);
      add_matrix(base + "/adam_m", param.adam_m);
      add_matrix(base + "/adam_v", param.adam_v);
    });
  }

  // Writes atomically: temp file in the same directory, flushed, then renamed over `path`.
  void write(const std::filesystem::path& path) const {
    std::vector<unsigned char> header(8 + 4 + 8 + 8);
    std::memcpy(header.data(), checkpoint_magic, 8);
    std::memcpy(header.data() + 8, &checkpoint_version, 4);
    const std::uint64_t size = payload_.size();
    const std::uint64_t checksum = fnv1a64(payload_.data(), payload_.size());
    std::memcpy(header.data() + 12, &size, 8);
    std::memcpy(header.data() + 20, &checksum, 8);
    std::filesystem::path temp = path;
    temp += ".tmp";
    {
      std::ofstream out(temp, std::ios::binary | std::ios::trunc);
      require(static_cast<bool>(out), "checkpoint: cannot open '", temp.string(), "' for writing");
      out.write(reinterpret_cast<const char*>(header.data()),
                static_cast<std::streamsize>(header.size()));
      out.write(reinterpret_cast<const char*>(payload_.data()),
                static_cast<std::streamsize>(payload_.size()));
      out.flush();
      require(static_cast<bool>(out), "checkpoint: writing '", temp.string(), "' failed");
    }
    std::error_code error;
    std::filesystem::rename(temp, path, error);
    require(!error, "checkpoint: renaming '", temp.string(), "' to '", path.string(),
            "' failed: ", error.message());
  }

 private:
  template <class T>
  void append(const T& value) {
    const auto* bytes = reinterpret_cast<const unsigned char*>(&value);
    payload_.insert(payload_.end(), bytes, bytes + sizeof(T));
  }

  void add_record(const std::string& name, RecordType type, Index rows, Index cols,
                  const void* data, std::size_t nbytes) {
    require(!names_.contains(name), "checkpoint: record '", name, "' written twice");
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

class CheckpointReader {
 public:
  explicit CheckpointReader(const std::filesystem::path& path) : path_(path.string()) {
    std::ifstream in(path, std::ios::binary);
    require(static_cast<bool>(in), "checkpoint '", path_, "': cannot open for reading");
    std::vector<unsigned char> file((std::istreambuf_iterator<char>(in)),
                                    std::istreambuf_iterator<char>());
    require(file.size() >= 28, "checkpoint '", path_, "': truncated, ", file.size(),
            " bytes is shorter than the 28-byte header");
    require(std::memcmp(file.data(), checkpoint_magic, 8) == 0, "checkpoint '", path_,
            "': bad magic, not a nasrl checkpoint");
    std::uint32_t version = 0;
    std::uint64_t size = 0;
    std::uint64_t checksum = 0;
    std::memcpy(&version, file.data() + 8, 4);
    std::memcpy(&size, file.data() + 12, 8);
    std::memcpy(&checksum, file.data() + 20, 8);
    require(version == checkpoint_version, "checkpoint '", path_, "': format version ", version,
            ", expected ", checkpoint_version);
    require(file.size() - 28 == size, "checkpoint '", path_, "': truncated or padded, payload is ",
            file.size() - 28, " bytes, header says ", size);
    require(fnv1a64(file.data() + 28, size) == checksum, "checkpoint '", path_,
            "': checksum mismatch, the file is corrupted");
    parse(file.data() + 28, size);
  }

  [[nodiscard]] bool contains(const std::string& name) const { return records_.contains(name); }

  // Reads a matrix and checks its scalar type and shape against `out` (a fixed-size or
  // already-sized dynamic matrix).
  template <class Derived>
  void read_matrix(const std::string& name, Eigen::PlainObjectBase<Derived>& out) const {
    using S = typename Derived::Scalar;
    const Record& record = find(name);
    require(record.type == record_type_of<S>(), "checkpoint '", path_, "': record '", name,
            "' has scalar type ", static_cast<int>(record.type), ", expected ",
            static_cast<int>(record_type_of<S>()));
    require(record.rows == out.rows() && record.cols == out.cols(), "checkpoint '", path_,
            "': record '", name, "' has shape ", record.rows, "x", record.cols, ", expected ",
            out.rows(), "x", out.cols());
    require(record.data.size() == static_cast<std::size_t>(out.size()) * sizeof(S), "checkpoint '",
            path_, "': record '", name, "' holds ", record.data.size(), " bytes, expected ",
            static_cast<std::size_t>(out.size()) * sizeof(S));
    if (out.size() != 0)  // an empty matrix has no data pointer to copy to
      std::memcpy(out.data(), record.data.data(), record.data.size());
  }

  [[nodiscard]] std::int64_t read_int(const std::string& name) const {
    const Record& record = find(name);
    require(record.type == RecordType::i64 && record.data.size() == 8, "checkpoint '", path_,
            "': record '", name, "' is not an integer");
    std::int64_t value = 0;
    std::memcpy(&value, record.data.data(), 8);
    return value;
  }

  [[nodiscard]] std::string read_bytes(const std::string& name) const {
    const Record& record = find(name);
    require(record.type == RecordType::bytes, "checkpoint '", path_, "': record '", name,
            "' is not a byte string");
    return {record.data.begin(), record.data.end()};
  }

  void read_rng(const std::string& name, Rng& rng) const {
    const std::string bytes = read_bytes(name);
    Rng::State state{};
    require(bytes.size() == sizeof(state), "checkpoint '", path_, "': record '", name, "' has ",
            bytes.size(), " bytes, expected an Rng state of ", sizeof(state));
    std::memcpy(state.data(), bytes.data(), sizeof(state));
    rng.set_state(state);
  }

  // Counterpart of CheckpointWriter::add_params; every shape must match the model's.
  template <class Model>
  void read_params(const std::string& prefix, Model& model) const {
    int index = 0;
    model.visit_params([&](auto& param) {
      const std::string base = prefix + "/" + std::to_string(index++);
      read_matrix(base + "/value", param.value);
      read_matrix(base + "/adam_m", param.adam_m);
      read_matrix(base + "/adam_v", param.adam_v);
    });
    require(!contains(prefix + "/" + std::to_string(index) + "/value"), "checkpoint '", path_,
            "': '", prefix, "' holds more than the ", index, " parameters of this model");
  }

 private:
  struct Record {
    RecordType type{};
    std::int64_t rows = 0;
    std::int64_t cols = 0;
    std::vector<unsigned char> data;
  };

  const Record& find(const std::string& name) const {
    const auto it = records_.find(name);
    require(it != records_.end(), "checkpoint '", path_, "': no record named '", name, "'");
    return it->second;
  }

  void parse(const unsigned char* data, std::uint64_t size) {
    std::uint64_t offset = 0;
    auto take = [&](void* out, std::uint64_t n) {
      require(offset + n <= size, "checkpoint '", path_, "': record table is truncated");
      std::memcpy(out, data + offset, n);
      offset += n;
    };
    while (offset < size) {
      std::uint32_t name_size = 0;
      take(&name_size, 4);
      std::string name(name_size, '\0');
      take(name.data(), name_size);
      Record record;
      std::uint32_t type = 0;
      std::uint64_t nbytes = 0;
      take(&type, 4);
      take(&record.rows, 8);
      take(&record.cols, 8);
      take(&nbytes, 8);
      require(offset + nbytes <= size, "checkpoint '", path_, "': record '", name,
              "' is truncated");
      record.type = static_cast<RecordType>(type);
      record.data.assign(data + offset, data + offset + nbytes);
      offset += nbytes;
      records_[name] = std::move(record);
    }
  }

  std::string path_;
  std::map<std::string, Record> records_;
};

}  // namespace nasrl::core

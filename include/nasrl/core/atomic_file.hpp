#pragma once
// Replacing a file whole: the bytes go to a temporary file beside it, which is then renamed over
// it, so a process that crashes or is killed (SIGKILL) at any moment leaves either the old file or
// the new one, never an empty or half-written one (opening the target itself would truncate it
// first). There is no fsync: a power loss or kernel crash right after a write may still lose it.

#include <filesystem>
#include <fstream>
#include <string_view>
#include <system_error>

#include "nasrl/core/error.hpp"

namespace nasrl::core {

// `who` starts the error messages; `temp_suffix` names the temporary (`path` + suffix), which
// processes writing the same path at once must choose distinct.
inline void write_file_atomically(const std::filesystem::path& path, std::string_view bytes,
                                  std::string_view who, std::string_view temp_suffix = ".tmp") {
  std::filesystem::path temp = path;
  temp += temp_suffix;
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    require(static_cast<bool>(out), who, ": cannot open '", temp.string(), "' for writing");
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    require(static_cast<bool>(out), who, ": writing '", temp.string(), "' failed");
  }
  std::error_code error;
  std::filesystem::rename(temp, path, error);
  require(!error, who, ": renaming '", temp.string(), "' to '", path.string(),
          "' failed: ", error.message());
}

}  // namespace nasrl::core

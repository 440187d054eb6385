#pragma once
// JSON form of PpoConfig (nlohmann-json; include this header only where JSON is wanted, the
// rest of nasrl needs only Eigen). Unknown keys and wrongly typed values are rejected with the
// key's name; keys that are absent keep their defaults.

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "nasrl/core/atomic_file.hpp"
#include "nasrl/core/error.hpp"
#include "nasrl/rl/config.hpp"

namespace nasrl::rl {

inline nlohmann::json to_json(const PpoConfig& config) {
  nlohmann::json json = nlohmann::json::object();
  visit_fields(config, [&](const char* name, const auto& value) {
    using T = std::decay_t<decltype(value)>;
    if constexpr (std::is_same_v<T, arch::SamplingMode>)
      json[name] = sampling_mode_name(value);
    else if constexpr (std::is_enum_v<T>)
      json[name] = to_string(value);
    else
      json[name] = value;
  });
  return json;
}

namespace detail {
// nlohmann converts 1.5 or 2^40 to an int without a word; a config value must fit exactly.
template <class T>
T checked_integer(const nlohmann::json& value, const char* name) {
  const bool fits =
      (value.is_number_unsigned() && std::in_range<T>(value.template get<std::uint64_t>())) ||
      (value.is_number_integer() && !value.is_number_unsigned() &&
       std::in_range<T>(value.template get<std::int64_t>()));
  core::require(fits, "PpoConfig JSON: key '", name, "' has value ", value.dump(),
                ", expected an integer in ", std::numeric_limits<T>::min(), "..",
                std::numeric_limits<T>::max());
  if (value.is_number_unsigned()) return static_cast<T>(value.template get<std::uint64_t>());
  return static_cast<T>(value.template get<std::int64_t>());
}
}  // namespace detail

inline PpoConfig config_from_json(const nlohmann::json& json, PpoConfig config = {}) {
  core::require(json.is_object(), "PpoConfig JSON: expected an object, got ", json.type_name());
  std::set<std::string> known;
  visit_fields(config, [&](const char* name, auto& value) {
    known.insert(name);
    const auto it = json.find(name);
    if (it == json.end()) return;
    using T = std::decay_t<decltype(value)>;
    try {
      if constexpr (std::is_same_v<T, arch::SamplingMode>)
        value = arch::parse_sampling_mode(it->template get<std::string>());
      else if constexpr (std::is_same_v<T, core::Schedule>)
        value = core::schedule_from_string(it->template get<std::string>());
      else if constexpr (std::is_same_v<T, ClipMode>)
        value = clip_mode_from_string(it->template get<std::string>());
      else if constexpr (std::is_same_v<T, StdMode>)
        value = std_mode_from_string(it->template get<std::string>());
      else if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>)
        value = detail::checked_integer<T>(*it, name);
      else if constexpr (std::is_same_v<T, std::vector<long>>) {
        core::require(it->is_array(), "PpoConfig JSON: key '", name, "' has value ", it->dump(),
                      ", expected an array of integers");
        T list;
        for (const auto& entry : *it) list.push_back(detail::checked_integer<long>(entry, name));
        value = std::move(list);
      } else
        value = it->template get<T>();
    } catch (const nlohmann::json::exception& error) {
      core::fail("PpoConfig JSON: key '", name, "' has value ", it->dump(), ": ", error.what());
    }
  });
  for (const auto& item : json.items())
    core::require(known.contains(item.key()), "PpoConfig JSON: unknown key '", item.key(), "'");
  return config;
}

// PpoConfig from JSON text; `source` names the text in errors (a file name, "--config").
// Returns a new config: `defaults` is never changed, so a refused text leaves nothing half-set.
inline PpoConfig parse_config(std::string_view text, const std::string& source,
                              const PpoConfig& defaults = {}) {
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& error) {
    core::fail("load_config: '", source, "' is not valid JSON: ", error.what());
  }
  return config_from_json(json, defaults);
}

inline PpoConfig load_config(const std::filesystem::path& path, const PpoConfig& defaults = {}) {
  std::error_code error;
  core::require(!std::filesystem::is_directory(path, error), "load_config: '", path.string(),
                "' is a directory, expected a JSON file");
  std::ifstream in(path, std::ios::binary);
  core::require(static_cast<bool>(in), "load_config: cannot open '", path.string(), "'");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return parse_config(text, path.string(), defaults);
}

inline void save_config(const PpoConfig& config, const std::filesystem::path& path) {
  core::write_file_atomically(path, to_json(config).dump(2) + "\n", "save_config");
}

}  // namespace nasrl::rl

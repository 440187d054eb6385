#pragma once
// JSON form of PpoConfig (nlohmann-json; include this header only where JSON is wanted, the
// rest of nasrl needs only Eigen). Unknown keys and wrongly typed values are rejected with the
// key's name; keys that are absent keep their defaults.

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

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
      else
        value = it->template get<T>();
    } catch (const nlohmann::json::exception& error) {
      core::fail("PpoConfig JSON: key '", name, "' has value ", it->dump(), ": ", error.what());
    }
  });
  for (const auto& item : json.items())
    core::require(known.contains(item.key()), "PpoConfig JSON: unknown key '", item.key(), "'");
  return config;
}

inline PpoConfig load_config(const std::filesystem::path& path, PpoConfig defaults = {}) {
  std::ifstream in(path);
  core::require(static_cast<bool>(in), "load_config: cannot open '", path.string(), "'");
  nlohmann::json json;
  try {
    in >> json;
  } catch (const nlohmann::json::exception& error) {
    core::fail("load_config: '", path.string(), "' is not valid JSON: ", error.what());
  }
  return config_from_json(json, defaults);
}

inline void save_config(const PpoConfig& config, const std::filesystem::path& path) {
  std::ofstream out(path);
  core::require(static_cast<bool>(out), "save_config: cannot write '", path.string(), "'");
  out << to_json(config).dump(2) << "\n";
}

}  // namespace nasrl::rl

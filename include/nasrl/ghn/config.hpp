#pragma once
// GhnConfig: the sizes of a graph hypernetwork, a structural aggregate used as a non-type template
// parameter because every one of them shapes storage. Defaults follow the HyperPPO reference.

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "nasrl/core/error.hpp"

namespace nasrl::ghn {

struct GhnConfig {
  int hidden = 16;             // node embedding size of the gated GNN
  int rounds = 1;              // message-passing rounds (each a forward and a backward sweep)
  int decoder_hidden = 64;     // weight decoder: hidden -> decoder_hidden -> decoder_features
  int decoder_features = 128;  //   -> max_tile * max_tile
  int max_tile = 256;          // the decoded weight tile is max_tile x max_tile
  int bias_hidden = 32;        // bias decoder: hidden -> bias_hidden -> 2 * max_tile

  friend constexpr bool operator==(const GhnConfig&, const GhnConfig&) = default;
};

// What a checkpoint records beside a GHN's parameters, checked on load: the dimensions and sizes
// they belong to.
inline std::vector<std::pair<std::string, std::int64_t>> checkpoint_header(
    const GhnConfig& config, std::int64_t obs_dim, std::int64_t act_dim, std::size_t scalar_bytes) {
  return {{"obs_dim", obs_dim},
          {"act_dim", act_dim},
          {"hidden", config.hidden},
          {"rounds", config.rounds},
          {"decoder_hidden", config.decoder_hidden},
          {"decoder_features", config.decoder_features},
          {"max_tile", config.max_tile},
          {"bias_hidden", config.bias_hidden},
          {"scalar_bytes", static_cast<std::int64_t>(scalar_bytes)}};
}

// Writer and Reader are core::CheckpointWriter / CheckpointReader (templates, so that every
// program naming a GhnConfig does not parse the checkpoint format).
template <class Writer>
void write_checkpoint_header(Writer& writer, const std::string& prefix, const GhnConfig& config,
                             std::int64_t obs_dim, std::int64_t act_dim, std::size_t scalar_bytes) {
  for (const auto& [name, value] : checkpoint_header(config, obs_dim, act_dim, scalar_bytes))
    writer.add_int(prefix + "/" + name, value);
}

// Refuses a checkpoint whose GHN had other dimensions or sizes, naming both values.
template <class Reader>
void check_checkpoint_header(const Reader& reader, const std::string& prefix, const char* what,
                             const GhnConfig& config, std::int64_t obs_dim, std::int64_t act_dim,
                             std::size_t scalar_bytes) {
  for (const auto& [name, value] : checkpoint_header(config, obs_dim, act_dim, scalar_bytes)) {
    const std::int64_t stored = reader.read_int(prefix + "/" + name);
    core::require(stored == value, what, ": checkpoint '", reader.source(), "' has ", prefix, "/",
                  name, " = ", stored, ", this GHN has ", value);
  }
}

}  // namespace nasrl::ghn

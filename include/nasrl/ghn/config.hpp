#pragma once
// GhnConfig: the sizes of a graph hypernetwork, a structural aggregate used as a non-type template
// parameter because every one of them shapes storage. Defaults follow the HyperPPO reference.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "nasrl/core/error.hpp"

namespace nasrl::ghn {

// How a layer width becomes the number that the networks reading an architecture see (the GHN's
// node features, HyperPPO's critic): linear is width / max, log2 is (log2(width) + 1) /
// (log2(max) + 1). Linear squashes the small widths near 0 (4 and 8 of 256: 0.016 and 0.031), so
// the GHN can hardly give a (4), an (8) and a (16) different weights; log2 spaces every doubling
// equally (0.33, 0.44, 0.56).
// docs/results/flagship.md, "Why the small estimates did not fly", measures both.
enum class WidthEncoding : int { linear = 0, log2 = 1 };

// 0 for a width of 0 (the graph's input node).
inline double encode_width(double width, double max_width, WidthEncoding encoding) {
  if (width <= 0) return 0.0;
  if (encoding == WidthEncoding::linear) return width / max_width;
  return (std::log2(width) + 1.0) / (std::log2(max_width) + 1.0);
}

struct GhnConfig {
  int hidden = 16;             // node embedding size of the gated GNN
  int rounds = 1;              // message-passing rounds (each a forward and a backward sweep)
  int decoder_hidden = 64;     // weight decoder: hidden -> decoder_hidden -> decoder_features
  int decoder_features = 128;  //   -> max_tile * max_tile
  int max_tile = 256;          // the decoded weight tile is max_tile x max_tile
  int bias_hidden = 32;        // bias decoder: hidden -> bias_hidden -> 2 * max_tile
  WidthEncoding width_encoding = WidthEncoding::log2;  // how node features encode widths

  friend constexpr bool operator==(const GhnConfig&, const GhnConfig&) = default;
};

// Features per graph node: its tensor's output and input widths (ghn::GatedGnn).
inline constexpr std::int64_t node_features = 2;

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
          {"node_features", node_features},
          {"width_encoding", static_cast<std::int64_t>(config.width_encoding)},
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
    // Checkpoints written before these records existed had one node feature, encoded linearly.
    const std::string record = prefix + "/" + name;
    std::int64_t stored = 0;
    if (reader.contains(record) || (name != "node_features" && name != "width_encoding"))
      stored = reader.read_int(record);
    else
      stored = name == "node_features" ? 1 : 0;
    core::require(stored == value, what, ": checkpoint '", reader.source(), "' has ", prefix, "/",
                  name, " = ", stored, ", this GHN has ", value);
  }
}

}  // namespace nasrl::ghn

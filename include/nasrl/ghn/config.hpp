#pragma once
// GhnConfig: the sizes of a graph hypernetwork, a structural aggregate used as a non-type template
// parameter because every one of them shapes storage. Defaults follow the HyperPPO reference.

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

}  // namespace nasrl::ghn

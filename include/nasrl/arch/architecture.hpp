#pragma once
// Architecture: the hidden widths of an MLP policy (obs -> h1 -> ... -> hL -> act), text form
// "128-32-32". The observation and action sizes are not part of it: they come from the task.

#include <algorithm>
#include <charconv>
#include <compare>
#include <cstddef>
#include <functional>
#include <initializer_list>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "nasrl/core/error.hpp"
#include "nasrl/core/types.hpp"

namespace nasrl::arch {

class SearchSpace;

class Architecture {
 public:
  Architecture() = default;

  explicit Architecture(std::vector<Index> widths) : widths_(std::move(widths)) {
    for (std::size_t i = 0; i < widths_.size(); ++i)
      core::require(widths_[i] > 0, "Architecture: hidden width #", i, " is ", widths_[i],
                    ", expected a positive width");
  }
  Architecture(std::initializer_list<Index> widths) : Architecture(std::vector<Index>(widths)) {}

  [[nodiscard]] const std::vector<Index>& widths() const { return widths_; }
  [[nodiscard]] int depth() const { return static_cast<int>(widths_.size()); }
  [[nodiscard]] Index width(std::size_t layer) const { return widths_.at(layer); }

  // "128-32-32"; the architecture without hidden layers is "linear" (it is not in the default
  // space, but a user-built one may hold it).
  [[nodiscard]] std::string to_string() const {
    if (widths_.empty()) return "linear";
    std::string text;
    for (std::size_t i = 0; i < widths_.size(); ++i) {
      if (i > 0) text += '-';
      text += std::to_string(widths_[i]);
    }
    return text;
  }

  // Parses "128-32-32": positive decimal widths separated by '-' ("linear" for no hidden layer).
  // Throws nasrl::Error naming the offending token for empty input, empty tokens ("64--8", and a
  // leading '-' as in "-4"), non-numeric, zero or out-of-range widths.
  static Architecture parse(std::string_view text) {
    core::require(!text.empty(), "Architecture::parse: empty text, expected widths like \"64-32\"");
    if (text == "linear") return {};
    std::vector<Index> widths;
    std::size_t start = 0;
    while (true) {
      const std::size_t end = std::min(text.find('-', start), text.size());
      const std::string_view token = text.substr(start, end - start);
      core::require(!token.empty(), "Architecture::parse: \"", text, "\" has an empty width at ",
                    "character ", start, " (negative widths and \"--\" are invalid), expected ",
                    "positive widths separated by '-'");
      long long value = 0;
      const auto [ptr, error] = std::from_chars(token.data(), token.data() + token.size(), value);
      core::require(error != std::errc::invalid_argument && ptr == token.data() + token.size(),
                    "Architecture::parse: token \"", token, "\" in \"", text,
                    "\" is not a number, expected a positive integer width");
      core::require(error != std::errc::result_out_of_range && value <= max_parsed_width,
                    "Architecture::parse: width \"", token, "\" in \"", text,
                    "\" is too large, expected at most ", max_parsed_width);
      core::require(value > 0, "Architecture::parse: width \"", token, "\" in \"", text,
                    "\" is zero, expected a positive width");
      widths.push_back(static_cast<Index>(value));
      if (end == text.size()) break;
      start = end + 1;
    }
    return Architecture(std::move(widths));
  }

  // parse(text), then checks that the result is in `space` (too deep, or a width or combination
  // the space does not hold, is an error naming it). Defined in search_space.hpp.
  static Architecture parse(std::string_view text, const SearchSpace& space);

  // Parameters of the policy obs_dim -> widths... -> act_dim: sum of (fan_in + 1) * fan_out over
  // every layer, the output layer included.
  [[nodiscard]] Index num_params(Index obs_dim, Index act_dim) const {
    core::require(obs_dim > 0 && act_dim > 0, "Architecture::num_params: obs_dim ", obs_dim,
                  " and act_dim ", act_dim, ", expected both positive");
    Index count = 0;
    Index fan_in = obs_dim;
    for (Index width : widths_) {
      count += (fan_in + 1) * width;
      fan_in = width;
    }
    return count + (fan_in + 1) * act_dim;
  }

  friend bool operator==(const Architecture&, const Architecture&) = default;
  friend auto operator<=>(const Architecture&, const Architecture&) = default;

  static constexpr long long max_parsed_width = 1 << 20;

 private:
  std::vector<Index> widths_;
};

struct ArchitectureHash {
  std::size_t operator()(const Architecture& arch) const {
    std::size_t hash = 0xcbf29ce484222325ULL;
    for (Index width : arch.widths()) {
      hash ^= std::hash<Index>{}(width) + 0x9e3779b97f4a7c15ULL + (hash << 6) + (hash >> 2);
    }
    return hash;
  }
};

}  // namespace nasrl::arch

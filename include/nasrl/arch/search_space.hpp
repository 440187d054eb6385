#pragma once
// SearchSpace: a numbered list of architectures, index <-> architecture both ways.
//
// Order: mlp() enumerates every combination of the widths for depths min_depth..max_depth and
// sorts it by parameter count, num_params(order.obs_dim, order.act_dim), ties broken by depth and
// then by the widths lexicographically. The default ParamOrder {1, 1} ranks by the size of the
// hidden part (a policy with one input and one output), so the indices do not depend on the task;
// pass the task's dimensions to rank by the real policy size. from_list() keeps the given order
// and filtered() keeps the parent's order.

#include <algorithm>
#include <cstddef>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "nasrl/arch/architecture.hpp"
#include "nasrl/core/error.hpp"

namespace nasrl::arch {

struct ParamOrder {
  Index obs_dim = 1;
  Index act_dim = 1;
};

class SearchSpace {
 public:
  using const_iterator = std::vector<Architecture>::const_iterator;

  // Bounds of mlp(), checked before anything is enumerated: the architectures are held in memory
  // (some 160 bytes each), and a policy of max_mlp_params floats is 1 GiB before its optimiser
  // state. Widths and the ParamOrder dimensions are bounded as Architecture::parse bounds widths,
  // which also keeps num_params' products far from overflowing.
  static constexpr std::size_t max_mlp_size = 1'000'000;
  static constexpr Index max_mlp_params = Index{1} << 28;

  // Every MLP with min_depth..max_depth hidden layers whose widths are drawn from `widths`; the
  // defaults give HyperPPO's 7 + 49 + 343 + 2401 = 2800 architectures.
  static SearchSpace mlp(std::vector<Index> widths = {4, 8, 16, 32, 64, 128, 256},
                         int max_depth = 4, int min_depth = 1, ParamOrder order = {}) {
    core::require(!widths.empty(),
                  "SearchSpace::mlp: empty width set, expected at least one width");
    core::require(min_depth >= 0 && max_depth >= min_depth, "SearchSpace::mlp: depths ", min_depth,
                  "..", max_depth, ", expected 0 <= min_depth <= max_depth");
    core::require(max_depth <= 16, "SearchSpace::mlp: max_depth ", max_depth,
                  " is too deep, expected at most 16");
    std::sort(widths.begin(), widths.end());
    for (std::size_t i = 0; i < widths.size(); ++i) {
      core::require(widths[i] > 0, "SearchSpace::mlp: width ", widths[i],
                    ", expected positive widths");
      core::require(widths[i] <= Architecture::max_parsed_width, "SearchSpace::mlp: width ",
                    widths[i], " is too large, expected at most ", Architecture::max_parsed_width,
                    " (Architecture::max_parsed_width)");
      core::require(i == 0 || widths[i] != widths[i - 1], "SearchSpace::mlp: width ", widths[i],
                    " is listed twice");
    }
    core::require(order.obs_dim <= Architecture::max_parsed_width &&
                      order.act_dim <= Architecture::max_parsed_width,
                  "SearchSpace::mlp: ParamOrder obs_dim ", order.obs_dim, " and act_dim ",
                  order.act_dim, ", expected at most ", Architecture::max_parsed_width, " each");
    // The largest architecture: max_depth layers of the largest width, or with min_depth 0 the
    // linear one where the task has more inputs and outputs than the widths.
    Architecture largest(std::vector<Index>(static_cast<std::size_t>(max_depth), widths.back()));
    if (min_depth == 0 && Architecture().num_params(order.obs_dim, order.act_dim) >
                              largest.num_params(order.obs_dim, order.act_dim))
      largest = Architecture();
    const Index largest_params = largest.num_params(order.obs_dim, order.act_dim);
    core::require(largest_params <= max_mlp_params, "SearchSpace::mlp: architecture ",
                  largest.to_string(), " has ", largest_params, " parameters for ", order.obs_dim,
                  " inputs and ", order.act_dim, " outputs, expected at most ", max_mlp_params,
                  " (SearchSpace::max_mlp_params)");
    // widths.size()^depth architectures per depth, saturated just above the bound.
    std::size_t size = 0;
    std::size_t per_depth = 1;
    for (int depth = 0; depth <= max_depth; ++depth) {
      if (depth >= min_depth) size += per_depth;
      core::require(size <= max_mlp_size, "SearchSpace::mlp: ", widths.size(), " widths at depths ",
                    min_depth, "..", max_depth, " give more than ", max_mlp_size,
                    " architectures, the bound SearchSpace::max_mlp_size");
      per_depth =
          per_depth > max_mlp_size / widths.size() ? max_mlp_size + 1 : per_depth * widths.size();
    }
    std::vector<Architecture> archs;
    for (int depth = min_depth; depth <= max_depth; ++depth) {
      std::vector<std::size_t> digits(static_cast<std::size_t>(depth), 0);
      while (true) {
        std::vector<Index> hidden(digits.size());
        for (std::size_t i = 0; i < digits.size(); ++i) hidden[i] = widths[digits[i]];
        archs.emplace_back(std::move(hidden));
        std::size_t position = digits.size();
        while (position > 0 && ++digits[position - 1] == widths.size()) digits[--position] = 0;
        if (position == 0) break;
      }
    }
    std::stable_sort(archs.begin(), archs.end(), [&](const Architecture& a, const Architecture& b) {
      const Index pa = a.num_params(order.obs_dim, order.act_dim);
      const Index pb = b.num_params(order.obs_dim, order.act_dim);
      if (pa != pb) return pa < pb;
      if (a.depth() != b.depth()) return a.depth() < b.depth();
      return a.widths() < b.widths();
    });
    return SearchSpace(std::move(archs));
  }

  // An explicit list, in the given order; duplicates are an error.
  static SearchSpace from_list(std::vector<Architecture> archs) {
    return SearchSpace(std::move(archs));
  }

  // The architectures for which keep(arch) is true, in this space's order.
  template <class Predicate>
  [[nodiscard]] SearchSpace filtered(Predicate&& keep) const {
    std::vector<Architecture> kept;
    for (const auto& arch : archs_)
      if (keep(arch)) kept.push_back(arch);
    return SearchSpace(std::move(kept));
  }

  [[nodiscard]] std::size_t size() const { return archs_.size(); }
  [[nodiscard]] const Architecture& operator[](std::size_t i) const { return archs_[i]; }
  [[nodiscard]] const Architecture& at(std::size_t i) const {
    core::require(i < archs_.size(), "SearchSpace::at: index ", i, " out of range, expected < ",
                  archs_.size());
    return archs_[i];
  }

  [[nodiscard]] bool contains(const Architecture& arch) const { return index_.contains(arch); }

  [[nodiscard]] std::size_t index_of(const Architecture& arch) const {
    const auto it = index_.find(arch);
    core::require(it != index_.end(), "SearchSpace::index_of: architecture \"", arch.to_string(),
                  "\" is not in this search space of ", archs_.size(), " architectures");
    return it->second;
  }

  [[nodiscard]] int min_depth() const { return min_depth_; }
  [[nodiscard]] int max_depth() const { return max_depth_; }
  [[nodiscard]] Index max_width() const { return max_width_; }

  [[nodiscard]] const_iterator begin() const { return archs_.begin(); }
  [[nodiscard]] const_iterator end() const { return archs_.end(); }
  [[nodiscard]] const std::vector<Architecture>& architectures() const { return archs_; }

 private:
  explicit SearchSpace(std::vector<Architecture> archs) : archs_(std::move(archs)) {
    core::require(!archs_.empty(), "SearchSpace: no architectures, expected at least one");
    min_depth_ = archs_.front().depth();
    index_.reserve(archs_.size());
    for (std::size_t i = 0; i < archs_.size(); ++i) {
      const auto [it, inserted] = index_.emplace(archs_[i], i);
      core::require(inserted, "SearchSpace: architecture \"", archs_[i].to_string(),
                    "\" appears twice (indices ", it->second, " and ", i, ")");
      min_depth_ = std::min(min_depth_, archs_[i].depth());
      max_depth_ = std::max(max_depth_, archs_[i].depth());
      for (Index width : archs_[i].widths()) max_width_ = std::max(max_width_, width);
    }
  }

  std::vector<Architecture> archs_;
  std::unordered_map<Architecture, std::size_t, ArchitectureHash> index_;
  int min_depth_ = 0;
  int max_depth_ = 0;
  Index max_width_ = 0;
};

inline Architecture Architecture::parse(std::string_view text, const SearchSpace& space) {
  Architecture arch = parse(text);
  core::require(arch.depth() <= space.max_depth(), "Architecture::parse: \"", text, "\" has ",
                arch.depth(), " hidden layers, too deep for the search space (at most ",
                space.max_depth(), ")");
  core::require(arch.depth() >= space.min_depth(), "Architecture::parse: \"", text, "\" has ",
                arch.depth(), " hidden layers, expected at least ", space.min_depth(),
                " in this search space");
  for (Index width : arch.widths())
    core::require(width <= space.max_width(), "Architecture::parse: width ", width, " in \"", text,
                  "\" exceeds the search space's largest width ", space.max_width());
  core::require(space.contains(arch), "Architecture::parse: \"", text,
                "\" is not in the search space of ", space.size(), " architectures");
  return arch;
}

}  // namespace nasrl::arch

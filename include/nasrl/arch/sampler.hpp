#pragma once
// Architecture samplers. Each returns indices into the SearchSpace it was built from:
//   UniformSampler    m distinct architectures, uniformly (without replacement within a call);
//   BiasedSampler     m distinct architectures; each draw picks a depth uniformly among the depths
//                     of the space, then an architecture of that depth uniformly (HyperPPO's
//                     "biased" sampling: probability inversely proportional to the number of
//                     architectures of that depth). A duplicate is redrawn within the same depth,
//                     so the depth shares stay equal while no depth is exhausted;
//   SequentialSampler walks a shuffled list of all indices and reshuffles at the end of each
//                     cycle (so one call spanning a cycle boundary may repeat an index).
// A sample depends only on the Rng and, for SequentialSampler, on the state that save() writes
// to a checkpoint: a resumed run draws the architectures an uninterrupted one draws.

#include <cstddef>
#include <numeric>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "nasrl/arch/search_space.hpp"
#include "nasrl/core/checkpoint.hpp"
#include "nasrl/core/error.hpp"
#include "nasrl/core/rng.hpp"
#include "nasrl/core/types.hpp"

namespace nasrl::arch {

namespace detail {
inline void require_sample_size(std::size_t m, std::size_t size, const char* who) {
  core::require(m <= size, who, ": asked for ", m, " distinct architectures, the space holds only ",
                size);
}
}  // namespace detail

class UniformSampler {
 public:
  explicit UniformSampler(const SearchSpace& space) : permutation_(space.size()) {
    for (std::size_t i = 0; i < permutation_.size(); ++i) permutation_[i] = i;
  }

  std::vector<std::size_t> sample(core::Rng& rng, std::size_t m) {
    detail::require_sample_size(m, permutation_.size(), "UniformSampler::sample");
    // From the identity each call (no state to checkpoint). Partial Fisher-Yates: the first m
    // entries become a uniform sample without replacement.
    std::iota(permutation_.begin(), permutation_.end(), std::size_t{0});
    for (std::size_t i = 0; i < m; ++i) {
      const auto j = i + rng.uniform_int(permutation_.size() - i);
      std::swap(permutation_[i], permutation_[j]);
    }
    return {permutation_.begin(), permutation_.begin() + static_cast<std::ptrdiff_t>(m)};
  }

 private:
  std::vector<std::size_t> permutation_;
};

class BiasedSampler {
 public:
  explicit BiasedSampler(const SearchSpace& space) : taken_(space.size(), false) {
    std::vector<std::vector<std::size_t>> by_depth(static_cast<std::size_t>(space.max_depth()) + 1);
    for (std::size_t i = 0; i < space.size(); ++i)
      by_depth[static_cast<std::size_t>(space[i].depth())].push_back(i);
    for (auto& group : by_depth)
      if (!group.empty()) groups_.push_back(std::move(group));
  }

  [[nodiscard]] std::size_t num_depths() const { return groups_.size(); }

  std::vector<std::size_t> sample(core::Rng& rng, std::size_t m) {
    detail::require_sample_size(m, taken_.size(), "BiasedSampler::sample");
    std::vector<std::size_t> picked;
    picked.reserve(m);
    std::vector<std::size_t> taken_per_group(groups_.size(), 0);
    while (picked.size() < m) {
      const auto g = rng.uniform_int(groups_.size());
      const auto& group = groups_[g];
      if (taken_per_group[g] == group.size()) continue;  // depth exhausted in this call
      std::size_t index = 0;
      do {
        index = group[rng.uniform_int(group.size())];
      } while (taken_[index]);
      taken_[index] = true;
      ++taken_per_group[g];
      picked.push_back(index);
    }
    for (std::size_t index : picked) taken_[index] = false;
    return picked;
  }

 private:
  std::vector<std::vector<std::size_t>> groups_;  // space indices of each present depth
  std::vector<bool> taken_;
};

class SequentialSampler {
 public:
  // The first sample() shuffles, so every sampler is built from the space alone.
  explicit SequentialSampler(const SearchSpace& space)
      : order_(space.size()), position_(space.size()) {
    for (std::size_t i = 0; i < order_.size(); ++i) order_[i] = i;
  }

  std::vector<std::size_t> sample(core::Rng& rng, std::size_t m) {
    std::vector<std::size_t> picked;
    picked.reserve(m);
    while (picked.size() < m) {
      if (position_ == order_.size()) {
        rng.shuffle(order_.begin(), order_.end());
        position_ = 0;
      }
      picked.push_back(order_[position_++]);
    }
    return picked;
  }

  void save(core::CheckpointWriter& writer, const std::string& prefix) const {
    Matrix<double> order(static_cast<Index>(order_.size()), 1);
    for (std::size_t i = 0; i < order_.size(); ++i)
      order(static_cast<Index>(i)) = static_cast<double>(order_[i]);
    writer.add_matrix(prefix + "/order", order);
    writer.add_int(prefix + "/position", static_cast<std::int64_t>(position_));
  }
  // Refuses (and keeps its state) unless the record is a permutation of this space's indices.
  void load(const core::CheckpointReader& reader, const std::string& prefix) {
    const auto size = static_cast<Index>(order_.size());
    Matrix<double> order(size, 1);  // read_matrix refuses another shape (another space)
    reader.read_matrix(prefix + "/order", order);
    const std::int64_t position = reader.read_int(prefix + "/position");
    core::require(position >= 0 && position <= size, "checkpoint '", reader.source(), "': ", prefix,
                  "/position = ", position, ", expected 0..", size);
    std::vector<std::size_t> loaded(order_.size());
    std::vector<bool> seen(order_.size(), false);
    for (Index i = 0; i < size; ++i) {
      const double value = order(i);
      const bool index = value >= 0 && value < static_cast<double>(size) &&
                         value == static_cast<double>(static_cast<std::size_t>(value));
      core::require(index && !seen[static_cast<std::size_t>(value)], "checkpoint '",
                    reader.source(), "': ", prefix, "/order[", i, "] = ", value,
                    ", expected each index 0..", size - 1, " once");
      loaded[static_cast<std::size_t>(i)] = static_cast<std::size_t>(value);
      seen[static_cast<std::size_t>(value)] = true;
    }
    order_ = std::move(loaded);
    position_ = static_cast<std::size_t>(position);
  }

 private:
  std::vector<std::size_t> order_;
  std::size_t position_;
};

enum class SamplingMode { uniform, biased, sequential };

inline SamplingMode parse_sampling_mode(std::string_view name) {
  if (name == "uniform") return SamplingMode::uniform;
  if (name == "biased") return SamplingMode::biased;
  if (name == "sequential") return SamplingMode::sequential;
  core::fail("parse_sampling_mode: \"", name, "\", expected uniform, biased or sequential");
}

// One of the three samplers chosen at run time (a trainer's configuration).
class Sampler {
 public:
  Sampler(SamplingMode mode, const SearchSpace& space) : sampler_(make(mode, space)) {}

  std::vector<std::size_t> sample(core::Rng& rng, std::size_t m) {
    return std::visit([&](auto& sampler) { return sampler.sample(rng, m); }, sampler_);
  }

  // The sampler's state between calls (only SequentialSampler has one).
  void save(core::CheckpointWriter& writer, const std::string& prefix) const {
    if (const auto* sequential = std::get_if<SequentialSampler>(&sampler_))
      sequential->save(writer, prefix);
  }
  void load(const core::CheckpointReader& reader, const std::string& prefix) {
    if (auto* sequential = std::get_if<SequentialSampler>(&sampler_))
      sequential->load(reader, prefix);
  }

 private:
  using Variant = std::variant<UniformSampler, BiasedSampler, SequentialSampler>;
  static Variant make(SamplingMode mode, const SearchSpace& space) {
    switch (mode) {
      case SamplingMode::uniform:
        return UniformSampler(space);
      case SamplingMode::biased:
        return BiasedSampler(space);
      case SamplingMode::sequential:
        return SequentialSampler(space);
    }
    core::fail("Sampler: unknown sampling mode ", static_cast<int>(mode));
  }

  Variant sampler_;
};

}  // namespace nasrl::arch

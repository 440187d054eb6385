#pragma once
// What GraphHyperNetwork's batched estimates share: task runners, the check that a policy has an
// architecture graph's layer shapes, and estimate_all's grouping of every layer of a search space
// by decoder block shape (the rows and columns it uses within one max_tile x max_tile tile), so
// that one GEMM per shape and tile column decodes all layers of that shape.

#include <algorithm>
#include <cstddef>
#include <map>
#include <sstream>
#include <utility>
#include <vector>

#include "nasrl/arch/search_space.hpp"
#include "nasrl/core/error.hpp"
#include "nasrl/core/thread_pool.hpp"
#include "nasrl/core/types.hpp"
#include "nasrl/ghn/arch_graph.hpp"

namespace nasrl::ghn {

// Runs task(i) for i < n on the calling thread: estimate_batch's default.
struct SerialFor {
  template <class Task>
  void operator()(std::size_t n, Task&& task) const {
    for (std::size_t i = 0; i < n; ++i) task(i);
  }
};

namespace detail {

// f(task, slot) for task < n on the pool; `slot` names the thread's scratch (caches, buffers).
template <class F>
void parallel_tasks(core::ThreadPool& pool, std::size_t n, F&& f) {
  pool.parallel_chunks(static_cast<Index>(n), 1, [&](Index begin, Index end, int slot) {
    for (Index t = begin; t < end; ++t)
      f(static_cast<std::size_t>(t), static_cast<std::size_t>(slot));
  });
}

// Fails, naming both shapes, unless `policy` (obs_dim inputs) has the layers of `graph`.
template <class Policy>
void require_policy_shape(const ArchGraph& graph, const Policy& policy, Index obs_dim,
                          const char* where) {
  bool ok = policy.num_layers() == graph.num_layers();
  for (std::size_t l = 0; ok && l < graph.num_layers(); ++l)
    ok = policy.weight(l).rows() == graph.layer(l).outputs &&
         policy.weight(l).cols() == graph.layer(l).inputs;
  if (ok) return;
  std::ostringstream shape;
  std::ostringstream expected;
  shape << policy.input_size();
  for (std::size_t l = 0; l < policy.num_layers(); ++l) shape << '-' << policy.weight(l).rows();
  expected << obs_dim;
  for (const auto& layer : graph.layers()) expected << '-' << layer.outputs;
  core::fail(where, ": policy has shape ", shape.str(), ", expected ", expected.str());
}

struct LayerRef {
  std::size_t policy = 0;
  std::size_t layer = 0;
};
struct BlockGroup {
  Index rows = 0;   // min(fan_out, tile)
  Index cols = 0;   // min(fan_in, tile)
  Index first = 0;  // first slot
  Index count = 0;
};
struct BlockGroups {
  std::vector<LayerRef> refs;           // by slot; the slots of one group are contiguous
  std::vector<std::size_t> slot;        // slot of (architecture i, layer l) at first_slot[i] + l
  std::vector<std::size_t> first_slot;  // per architecture
  std::vector<BlockGroup> groups;
  std::vector<std::pair<std::size_t, Index>> tasks;  // (group, tile column)
};

// Every layer of every architecture of `space`, grouped by block shape; on_graph(i, graph) sees
// each architecture's graph first (the caller's shape checks).
template <class OnGraph>
BlockGroups group_layers(const arch::SearchSpace& space, Index obs_dim, Index act_dim, Index tile,
                         OnGraph&& on_graph) {
  BlockGroups result;
  std::map<std::pair<Index, Index>, std::vector<std::size_t>> by_shape;  // -> flat layer ids
  std::vector<LayerRef> flat;
  ArchGraph graph;
  for (std::size_t i = 0; i < space.size(); ++i) {
    graph.assign(space[i], obs_dim, act_dim);
    on_graph(i, graph);
    result.first_slot.push_back(flat.size());
    for (std::size_t l = 0; l < graph.num_layers(); ++l) {
      const auto& shape = graph.layer(l);
      by_shape[{std::min(shape.outputs, tile), std::min(shape.inputs, tile)}].push_back(
          flat.size());
      flat.push_back({i, l});
    }
  }
  result.slot.resize(flat.size());
  for (const auto& [shape, members] : by_shape) {
    const BlockGroup group{shape.first, shape.second, static_cast<Index>(result.refs.size()),
                           static_cast<Index>(members.size())};
    for (std::size_t id : members) {
      result.slot[id] = result.refs.size();
      result.refs.push_back(flat[id]);
    }
    for (Index c = 0; c < group.cols; ++c) result.tasks.emplace_back(result.groups.size(), c);
    result.groups.push_back(group);
  }
  return result;
}

}  // namespace detail
}  // namespace nasrl::ghn

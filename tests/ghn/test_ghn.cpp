#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <nasrl/arch/search_space.hpp>
#include <nasrl/ghn/graph_hypernetwork.hpp>
#include <string>
#include <vector>

#include "../support/corrupt_records.hpp"

using namespace nasrl;
using arch::Architecture;
using core::Rng;

namespace {

// A GHN small enough that every entry of every parameter is checked by finite differences, with
// a 4 x 4 tile so that tiling in both directions is cheap to exercise.
constexpr ghn::GhnConfig tiny{.hidden = 3,
                              .rounds = 2,
                              .decoder_hidden = 5,
                              .decoder_features = 4,
                              .max_tile = 4,
                              .bias_hidden = 3};

struct GradientCheck {
  double max_error = 0;
  Index entries = 0;
  std::string worst;
};

// Finite differences of loss = sum(c .* policy(x; GHN(arch))) against ghn.backward. `select`
// returns the entry indices of parameter p to check.
template <class Ghn, class Select>
GradientCheck check_ghn_gradients(Ghn& ghn, const Architecture& arch, Index batch,
                                  std::uint64_t seed, Select&& select) {
  Rng rng{seed};
  auto policy = ghn.make_policy(arch);
  typename Ghn::EstimateCache cache;
  Matrix<double> x(ghn.obs_dim(), batch), c(ghn.act_dim(), batch);
  for (Index k = 0; k < x.size(); ++k) x.data()[k] = rng.normal();
  for (Index k = 0; k < c.size(); ++k) c.data()[k] = rng.normal();
  auto loss = [&] {
    ghn.estimate(arch, cache, policy);
    return (policy.forward(x).array() * c.array()).sum();
  };
  core::zero_grad(ghn);
  loss();
  core::zero_grad(policy);
  policy.backward(c);
  ghn.backward(cache, policy);
  std::vector<Matrix<double>> analytic;
  ghn.visit_params([&](auto& p) { analytic.push_back(p.grad); });

  GradientCheck result;
  std::size_t index = 0;
  const double step = 1e-6;
  ghn.visit_params([&](auto& p) {
    for (Index k : select(index, p)) {
      double& entry = p.value.data()[k];
      const double original = entry;
      entry = original + step;
      const double plus = loss();
      entry = original - step;
      const double minus = loss();
      entry = original;
      const double numeric = (plus - minus) / (2 * step);
      const double a = analytic[index].data()[k];
      const double error = std::abs(a - numeric) / std::max({std::abs(a), std::abs(numeric), 1e-2});
      ++result.entries;
      if (!(error <= result.max_error)) {
        result.max_error = std::isnan(error) ? INFINITY : error;
        result.worst = "param " + std::to_string(index) + " entry " + std::to_string(k) +
                       ": analytic " + std::to_string(a) + ", numeric " + std::to_string(numeric);
      }
    }
    ++index;
  });
  return result;
}

// Each default-size GHN holds 2 x 8.4 M floats (value, grad), which costs seconds of
// first-touch page faults on the CI machines: read-only tests share one.
const ghn::GraphHyperNetwork<float>& shared_ghn() {
  static const ghn::GraphHyperNetwork<float> instance = [] {
    Rng rng{100};
    return ghn::GraphHyperNetwork<float>(18, 4, rng);
  }();
  return instance;
}

template <class P>
std::vector<Index> all_entries(const P& p) {
  std::vector<Index> entries(static_cast<std::size_t>(p.size()));
  for (Index k = 0; k < p.size(); ++k) entries[static_cast<std::size_t>(k)] = k;
  return entries;
}

}  // namespace

TEST_CASE("ArchGraph lists input, weight and bias nodes in a chain", "[ghn]") {
  const ghn::ArchGraph graph(Architecture{64, 8}, 18, 4);
  REQUIRE(graph.num_nodes() == 7);
  REQUIRE(graph.num_layers() == 3);
  CHECK(graph.kind(0) == ghn::NodeKind::input);
  CHECK(graph.kind(1) == ghn::NodeKind::weight);
  CHECK(graph.kind(2) == ghn::NodeKind::bias);
  CHECK(graph.feature(0) == 0);
  CHECK(graph.feature(1) == 64);
  CHECK(graph.feature(2) == 64);
  CHECK(graph.feature(5) == 4);
  CHECK(graph.fan_in_feature(0) == 0);  // the input node
  CHECK(graph.fan_in_feature(1) == 18);
  CHECK(graph.fan_in_feature(2) == 0);  // a bias has one dimension
  CHECK(graph.fan_in_feature(5) == 8);  // the output layer sees its 8 inputs
  CHECK(graph.layer(0) == ghn::LayerShape{18, 64});
  CHECK(graph.layer(1) == ghn::LayerShape{64, 8});
  CHECK(graph.layer(2) == ghn::LayerShape{8, 4});
  CHECK(graph.layer_of(4) == 1);
  CHECK_THROWS_WITH(graph.kind(7), Catch::Contains("node 7 out of range"));
}

TEST_CASE("GHN gradients match finite differences for every parameter (small config)",
          "[ghn][grad]") {
  Rng rng{1};
  // obs 6 > tile 4 and widths 7, 9 > 4 tile both dimensions of the decoded weights
  ghn::GraphHyperNetwork<double, tiny> ghn(6, 3, rng);
  const std::vector<Architecture> archs{{}, {2}, {7, 9}, {9, 2, 5, 7}};
  for (std::size_t a = 0; a < archs.size(); ++a) {
    INFO("architecture " << archs[a].to_string());
    const auto result = check_ghn_gradients(
        ghn, archs[a], 3, 10 + a, [](std::size_t, const auto& p) { return all_entries(p); });
    INFO(result.worst);
    CHECK(result.entries == core::num_params(ghn));
    CHECK(result.max_error < 1e-6);
  }
}

TEST_CASE("GHN gradients match finite differences (default config)", "[ghn][grad][slow]") {
  Rng rng{2};
  // Every entry of every parameter except the two largest (the last Linear of each decoder,
  // 128 x 65536 and 32 x 512 weights with their biases): there 300 entries in the columns the
  // architecture uses (non-zero gradients) and 100 anywhere are checked.
  const auto select = [](std::size_t, const auto& p) {
    if (p.size() < 10000) return all_entries(p);
    Rng pick{static_cast<std::uint64_t>(p.size())};
    std::vector<Index> entries;
    std::vector<Index> used;
    for (Index k = 0; k < p.size(); ++k)
      if (p.grad.data()[k] != 0) used.push_back(k);
    for (int i = 0; i < 300 && !used.empty(); ++i)
      entries.push_back(used[pick.uniform_int(used.size())]);
    for (int i = 0; i < 100; ++i)
      entries.push_back(static_cast<Index>(pick.uniform_int(static_cast<std::uint64_t>(p.size()))));
    return entries;
  };
  SECTION("depth 1, width 256") {
    ghn::GraphHyperNetwork<double> ghn(18, 4, rng);
    const auto result = check_ghn_gradients(ghn, Architecture{256}, 2, 20, select);
    INFO(result.worst);
    CHECK(result.max_error < 1e-6);
  }
  SECTION("depth 4, widths 4 and 256, obs 300 > tile") {
    ghn::GraphHyperNetwork<double> ghn(300, 4, rng);
    const auto result = check_ghn_gradients(ghn, Architecture{4, 256, 4, 256}, 2, 21, select);
    INFO(result.worst);
    CHECK(result.max_error < 1e-6);
  }
}

TEST_CASE("sliced decoding equals full decoding then slicing", "[ghn]") {
  Rng rng{3};
  using Ghn = ghn::GraphHyperNetwork<float>;
  SECTION("default config, layers within and beyond one 256 x 256 tile") {
    Ghn ghn(300, 4, rng);
    for (const Architecture& arch :
         {Architecture{4}, Architecture{64, 64}, Architecture{256, 4, 256}, Architecture{300, 8}}) {
      INFO(arch.to_string());
      Ghn::EstimateCache cache;
      auto sliced = ghn.make_policy(arch);
      auto full = ghn.make_policy(arch);
      ghn.estimate(arch, cache, sliced);
      ghn.estimate_full_decode(arch, cache, full);
      for (std::size_t l = 0; l < sliced.num_layers(); ++l) {
        CHECK(sliced.weight(l).value == full.weight(l).value);
        CHECK(sliced.bias(l).value == full.bias(l).value);
      }
    }
  }
  SECTION("small config, every tiling direction, and their backward passes agree") {
    ghn::GraphHyperNetwork<double, tiny> ghn(6, 3, rng);
    const Architecture arch{9, 2, 5};
    decltype(ghn)::EstimateCache cache;
    auto sliced = ghn.make_policy(arch);
    auto full = ghn.make_policy(arch);
    ghn.estimate(arch, cache, sliced);
    ghn.estimate_full_decode(arch, cache, full);
    for (std::size_t l = 0; l < sliced.num_layers(); ++l) {
      CHECK(sliced.weight(l).value == full.weight(l).value);
      CHECK(sliced.bias(l).value == full.bias(l).value);
      sliced.weight(l).grad.setRandom();
      sliced.bias(l).grad.setRandom();
    }
    core::zero_grad(ghn);
    ghn.backward(cache, sliced);
    std::vector<Matrix<double>> block_grads;
    ghn.visit_params([&](auto& p) { block_grads.push_back(p.grad); });
    core::zero_grad(ghn);
    ghn.backward_full_decode(cache, sliced);
    std::size_t i = 0;
    ghn.visit_params([&](auto& p) {
      INFO("param " << i);
      CHECK((p.grad - block_grads[i]).cwiseAbs().maxCoeff() <=
            1e-12 * (1 + p.grad.cwiseAbs().maxCoeff()));
      ++i;
    });
  }
}

TEST_CASE("batched estimate and backward equal one architecture after the other bitwise", "[ghn]") {
  Rng rng{9};
  using Ghn = ghn::GraphHyperNetwork<float>;
  Ghn ghn(18, 4, rng);
  // Depths 1..4, two of one depth, widths within and beyond the 256 x 256 tile.
  const std::vector<Architecture> archs{Architecture{64, 64}, Architecture{4},
                                        Architecture{256, 8, 300, 16}, Architecture{32, 128},
                                        Architecture{16, 256, 4}};
  std::vector<Ghn::EstimateCache> caches(archs.size()), batch_caches(archs.size());
  std::vector<Ghn::Policy> policies, batch_policies;
  for (const auto& arch : archs) {
    policies.push_back(ghn.make_policy(arch));
    batch_policies.push_back(ghn.make_policy(arch));
  }
  for (std::size_t a = 0; a < archs.size(); ++a) ghn.estimate(archs[a], caches[a], policies[a]);
  SECTION("serially") {
    ghn.estimate_batch(archs, batch_caches, batch_policies);
  }
  SECTION("with tasks run in reverse order, as a thread pool may") {
    ghn.estimate_batch(archs, batch_caches, batch_policies, [](std::size_t n, auto&& task) {
      for (std::size_t i = n; i-- > 0;) task(i);
    });
  }
  for (std::size_t a = 0; a < archs.size(); ++a) {
    INFO(archs[a].to_string());
    for (std::size_t l = 0; l < policies[a].num_layers(); ++l) {
      CHECK(batch_policies[a].weight(l).value == policies[a].weight(l).value);
      CHECK(batch_policies[a].bias(l).value == policies[a].bias(l).value);
      Rng grad_rng{100 + a * 10 + l};
      auto& weight_grad = policies[a].weight(l).grad;
      auto& bias_grad = policies[a].bias(l).grad;
      for (Index k = 0; k < weight_grad.size(); ++k)
        weight_grad.data()[k] = static_cast<float>(grad_rng.normal());
      for (Index k = 0; k < bias_grad.size(); ++k)
        bias_grad.data()[k] = static_cast<float>(grad_rng.normal());
    }
  }
  auto gradients = [&] {
    std::vector<Matrix<float>> grads;
    ghn.visit_params([&](auto& p) { grads.push_back(p.grad); });
    return grads;
  };
  core::zero_grad(ghn);
  for (std::size_t a = 0; a < archs.size(); ++a) ghn.backward(caches[a], policies[a]);
  const auto one_by_one = gradients();
  core::zero_grad(ghn);
  ghn.backward_batch(batch_caches, policies);
  const auto batched = gradients();
  // The decoder pass's tasks in reverse order, as a thread pool may run them.
  core::zero_grad(ghn);
  ghn.backward_batch(batch_caches, policies, nullptr, [](std::size_t n, auto&& task) {
    for (std::size_t i = n; i-- > 0;) task(i);
  });
  const auto reversed = gradients();
  for (std::size_t i = 0; i < one_by_one.size(); ++i) {
    INFO("param " << i);
    CHECK((batched[i].array() == one_by_one[i].array()).all());
    CHECK((reversed[i].array() == one_by_one[i].array()).all());
  }
  // Factored records of the batch are those of one by one, in the same order.
  std::vector<float> records, batch_records;
  for (std::size_t a = 0; a < archs.size(); ++a) ghn.backward(caches[a], policies[a], &records);
  ghn.backward_batch(batch_caches, policies, &batch_records);
  CHECK(batch_records == records);
}

TEST_CASE("factored decoder gradients, applied, equal the direct backward bitwise", "[ghn]") {
  Rng rng{8};
  using Ghn = ghn::GraphHyperNetwork<double, tiny>;
  Ghn ghn(6, 3, rng);
  // Tiling in both directions, and two architectures in a row as in a HyperPPO minibatch.
  const std::vector<Architecture> archs{Architecture{9, 2, 5}, Architecture{3}};
  std::vector<Ghn::EstimateCache> caches(archs.size());
  std::vector<Ghn::Policy> policies;
  for (std::size_t a = 0; a < archs.size(); ++a) {
    policies.push_back(ghn.make_policy(archs[a]));
    ghn.estimate(archs[a], caches[a], policies[a]);
    for (std::size_t l = 0; l < policies[a].num_layers(); ++l) {
      policies[a].weight(l).grad.setRandom();
      policies[a].bias(l).grad.setRandom();
    }
  }
  auto gradients = [&] {
    std::vector<Matrix<double>> grads;
    ghn.visit_params([&](auto& p) { grads.push_back(p.grad); });
    return grads;
  };
  core::zero_grad(ghn);
  for (std::size_t a = 0; a < archs.size(); ++a) ghn.backward(caches[a], policies[a]);
  const auto direct = gradients();

  core::zero_grad(ghn);
  std::vector<double> records;
  for (std::size_t a = 0; a < archs.size(); ++a) ghn.backward(caches[a], policies[a], &records);
  // Per weight layer [rows, cols, 4 features, tile gradient]; tiles are 4 x 4: layers 9x6, 2x9,
  // 5x2, 3x5 and 3x6, 3x3 keep 16 + 8 + 8 + 12 and 12 + 9 tile entries.
  CHECK(records.size() == 6 * (2 + 4) + 16 + 8 + 8 + 12 + 12 + 9);
  // Before the records are applied, the weight decoder's last Linear (the two parameters before
  // the bias decoder's four) has no gradient, the others have theirs.
  const auto before = gradients();
  const std::size_t out_weight = before.size() - 6;
  const std::size_t out_bias = before.size() - 5;
  CHECK(before[out_weight].isZero());
  CHECK(before[out_bias].isZero());
  for (std::size_t i = 0; i < out_weight; ++i) CHECK(before[i] == direct[i]);
  ghn.apply_factored_gradients(records);
  const auto factored = gradients();
  REQUIRE(factored.size() == direct.size());
  for (std::size_t i = 0; i < direct.size(); ++i) {
    INFO("param " << i);
    CHECK(factored[i] == direct[i]);
  }

  SECTION("a scale multiplies the applied gradient") {
    core::zero_grad(ghn);
    ghn.apply_factored_gradients(records, 0.5);
    const auto halved = gradients();
    CHECK(halved[out_weight] == 0.5 * direct[out_weight]);
    CHECK(halved[out_bias] == 0.5 * direct[out_bias]);
  }
  SECTION("truncated or malformed records are rejected with the position") {
    std::vector<double> truncated(records.begin(), records.end() - 1);
    CHECK_THROWS_WITH(ghn.apply_factored_gradients(truncated),
                      Catch::Contains("needs") && Catch::Contains("left"));
    std::vector<double> bad_shape = records;
    bad_shape[0] = 2.5;
    CHECK_THROWS_WITH(ghn.apply_factored_gradients(bad_shape),
                      Catch::Contains("record at value 0 has shape 2.5x"));
  }
}

TEST_CASE("estimated tensors follow the tile layout and the normalisation", "[ghn]") {
  Rng rng{4};
  ghn::GraphHyperNetwork<float> ghn(300, 4, rng);
  const Architecture arch{260, 16};
  decltype(ghn)::EstimateCache cache;
  auto policy = ghn.make_policy(arch);
  ghn.estimate(arch, cache, policy);
  const auto& decoder = ghn.weight_decoder();
  const auto& biases = ghn.bias_decoder();
  for (std::size_t l = 0; l < policy.num_layers(); ++l) {
    const auto& w = policy.weight(l).value;
    const auto& b = policy.bias(l).value;
    const double scale = std::sqrt(2.0 / static_cast<double>(w.cols()));
    const auto z = cache.weight_features().col(static_cast<Index>(l));
    for (Index i : {Index{0}, Index{3}, std::min<Index>(w.rows() - 1, 255)})
      for (Index j : {Index{0}, Index{2}, std::min<Index>(w.cols() - 1, 255)}) {
        const Index row = i * 256 + j;
        const double raw = decoder.out_weight.value.col(row).dot(z) + decoder.out_bias.value(row);
        // Float sums of 128 products agree to rounding of the sum of their magnitudes, not of
        // the (possibly cancelling) result.
        const double magnitude = decoder.out_weight.value.col(row).cwiseAbs().dot(z.cwiseAbs()) +
                                 std::abs(decoder.out_bias.value(row));
        CHECK(w(i, j) == Approx(raw * scale).epsilon(1e-5).margin(1e-6 * magnitude * scale));
      }
    const auto y = cache.bias_features().col(static_cast<Index>(l));
    for (Index j : {Index{0}, b.size() - 1}) {
      const Index row = 256 + j % 256;
      const double raw = biases.out_weight.value.col(row).dot(y) + biases.out_bias.value(row);
      CHECK(b(j) == Approx(std::tanh(0.2 * raw)).epsilon(1e-5));
    }
  }
  // layer 0 is 260 x 300 and layer 1 16 x 260: beyond 256 the tile repeats
  const auto& w0 = policy.weight(0).value;
  CHECK(w0.block(256, 0, 4, 256) == w0.block(0, 0, 4, 256));
  CHECK(w0.block(0, 256, 260, 44) == w0.block(0, 0, 260, 44));
  CHECK(policy.weight(1).value.rightCols(4) == policy.weight(1).value.leftCols(4));
  CHECK(policy.bias(0).value.tail(4) == policy.bias(0).value.head(4));
}

TEST_CASE("same seed gives the same GHN and the same weights", "[ghn]") {
  Rng a{7}, b{7}, c{8};
  const ghn::GraphHyperNetwork<float> first(18, 4, a), second(18, 4, b), other(18, 4, c);
  const Architecture arch{32, 16};
  const auto pa = first.estimate(arch), pb = second.estimate(arch), pc = other.estimate(arch);
  for (std::size_t l = 0; l < pa.num_layers(); ++l) {
    CHECK(pa.weight(l).value == pb.weight(l).value);
    CHECK(pa.bias(l).value == pb.bias(l).value);
    CHECK(pa.weight(l).value != pc.weight(l).value);
  }
  CHECK(pa.weight(0).value.allFinite());
  CHECK(pa.weight(0).value.cwiseAbs().maxCoeff() > 0);
}

TEST_CASE("a reused cache gives the same estimate as a fresh one", "[ghn]") {
  const auto& ghn = shared_ghn();
  ghn::GraphHyperNetwork<float>::EstimateCache cache;
  for (const Architecture& arch :
       {Architecture{256, 256, 256, 256}, Architecture{4}, Architecture{8, 128}}) {
    auto policy = ghn.make_policy(arch);
    ghn.estimate(arch, cache, policy);
    const auto fresh = ghn.estimate(arch);
    for (std::size_t l = 0; l < policy.num_layers(); ++l) {
      CHECK(policy.weight(l).value == fresh.weight(l).value);
      CHECK(policy.bias(l).value == fresh.bias(l).value);
    }
  }
}

TEST_CASE("estimate_all matches one-by-one estimates for any thread count", "[ghn]") {
  const auto& ghn = shared_ghn();
  const auto space = arch::SearchSpace::mlp({4, 16, 64}, 3);  // 39 architectures
  const auto one = ghn.estimate_all(space, 1);
  const auto three = ghn.estimate_all(space, 3);
  REQUIRE(one.size() == space.size());
  for (std::size_t i = 0; i < space.size(); ++i) {
    REQUIRE(one[i].hidden_widths() == space[i].widths());
    const auto single = ghn.estimate(space[i]);
    for (std::size_t l = 0; l < single.num_layers(); ++l) {
      CHECK(one[i].weight(l).value == three[i].weight(l).value);
      CHECK(one[i].weight(l).value.isApprox(single.weight(l).value, 1e-5f));
      CHECK(one[i].bias(l).value.isApprox(single.bias(l).value, 1e-5f));
    }
  }
  auto reused = one;
  ghn.estimate_all(space, reused, 2);
  CHECK(reused[5].weight(0).value == one[5].weight(0).value);
  std::vector<ghn::GraphHyperNetwork<float>::Policy> wrong;
  CHECK_THROWS_WITH(ghn.estimate_all(space, wrong, 1),
                    Catch::Contains("0 policies for a space of 39"));
  CHECK_THROWS_WITH(ghn.estimate_all(space, 0), Catch::Contains("threads = 0"));
}

TEST_CASE("GHN rejects mismatched policies and caches", "[ghn]") {
  Rng rng{11};
  ghn::GraphHyperNetwork<float, tiny> ghn(18, 4, rng);
  decltype(ghn)::EstimateCache cache;
  auto policy = ghn.make_policy(Architecture{64, 64});
  CHECK_THROWS_WITH(ghn.estimate(Architecture{64, 32}, cache, policy),
                    Catch::Contains("policy has shape 18-64-64-4, expected 18-64-32-4"));
  CHECK_THROWS_WITH(ghn.backward(decltype(ghn)::EstimateCache{}, policy),
                    Catch::Contains("the cache holds no estimate"));
  ghn.estimate(Architecture{64, 64}, cache, policy);
  const auto other = ghn.make_policy(Architecture{4});
  CHECK_THROWS_WITH(ghn.backward(cache, other), Catch::Contains("expected 18-64-64-4"));
  using TinyGhn = ghn::GraphHyperNetwork<float, tiny>;
  CHECK_THROWS_WITH(TinyGhn(0, 4, rng), Catch::Contains("obs_dim = 0"));
}

TEST_CASE("GHN parameters survive a checkpoint round trip", "[ghn]") {
  Rng rng{12};
  ghn::GraphHyperNetwork<float> saved(18, 4, rng);
  const auto path = std::filesystem::temp_directory_path() / "nasrl_test_ghn.ckpt";
  {
    core::CheckpointWriter writer;
    saved.save(writer, "ghn");
    writer.write(path);
  }
  const core::CheckpointReader reader(path);
  Rng other{13};
  ghn::GraphHyperNetwork<float> loaded(18, 4, other);
  loaded.load(reader, "ghn");
  const Architecture arch{16, 8};
  CHECK(loaded.estimate(arch).weight(0).value == saved.estimate(arch).weight(0).value);
  std::vector<Matrix<float>> saved_values, loaded_values;
  saved.visit_params([&](auto& p) { saved_values.push_back(p.value); });
  loaded.visit_params([&](auto& p) { loaded_values.push_back(p.value); });
  CHECK(loaded_values == saved_values);

  // header mismatches are found before any parameter is read; small GHNs keep this cheap
  ghn::GraphHyperNetwork<float, tiny> wrong_obs(17, 4, other);
  CHECK_THROWS_WITH(wrong_obs.load(reader, "ghn"),
                    Catch::Contains("obs_dim = 18, this GHN has 17"));
  ghn::GraphHyperNetwork<float, tiny> wrong_config(18, 4, other);
  CHECK_THROWS_WITH(wrong_config.load(reader, "ghn"),
                    Catch::Contains("hidden = 16, this GHN has 3"));
  {
    core::CheckpointWriter writer;
    ghn::GraphHyperNetwork<float, tiny>(18, 4, other).save(writer, "tiny");
    writer.write(path);
  }
  ghn::GraphHyperNetwork<double, tiny> wrong_scalar(18, 4, other);
  CHECK_THROWS_WITH(wrong_scalar.load(core::CheckpointReader(path), "tiny"),
                    Catch::Contains("scalar_bytes = 4, this GHN has 8"));
  std::filesystem::remove(path);
}

TEST_CASE("widths are encoded evenly per doubling by default, or as a share of the largest",
          "[ghn]") {
  using ghn::WidthEncoding;
  CHECK(ghn::encode_width(4, 256, WidthEncoding::log2) == Approx(3.0 / 9.0));
  CHECK(ghn::encode_width(8, 256, WidthEncoding::log2) == Approx(4.0 / 9.0));
  CHECK(ghn::encode_width(256, 256, WidthEncoding::log2) == 1.0);
  CHECK(ghn::encode_width(1, 256, WidthEncoding::log2) == Approx(1.0 / 9.0));
  CHECK(ghn::encode_width(8, 256, WidthEncoding::linear) == 8.0 / 256.0);
  CHECK(ghn::encode_width(0, 256, WidthEncoding::log2) == 0.0);  // the graph's input node
  CHECK(ghn::GhnConfig{}.width_encoding == WidthEncoding::log2);
}

TEST_CASE("the width encoding changes the estimate and is checked on load", "[ghn]") {
  constexpr ghn::GhnConfig tiny_linear = [] {
    ghn::GhnConfig c = tiny;
    c.width_encoding = ghn::WidthEncoding::linear;
    return c;
  }();
  Rng a{31}, b{31};
  ghn::GraphHyperNetwork<double, tiny> spaced(3, 2, a);
  ghn::GraphHyperNetwork<double, tiny_linear> linear(3, 2, b);
  const Architecture arch{2, 3};
  CHECK(spaced.estimate(arch).weight(0).value != linear.estimate(arch).weight(0).value);

  // The encoding is part of the checkpoint: a linear GHN reads a linear one, the default refuses
  // it naming the field.
  core::CheckpointWriter writer;
  linear.save(writer, "ghn");
  const core::CheckpointReader linear_checkpoint(writer.image(), "linear");
  Rng c{32};
  ghn::GraphHyperNetwork<double, tiny_linear> reloaded(3, 2, c);
  reloaded.load(linear_checkpoint, "ghn");
  CHECK(reloaded.estimate(arch).weight(0).value == linear.estimate(arch).weight(0).value);
  CHECK_THROWS_WITH(spaced.load(linear_checkpoint, "ghn"),
                    Catch::Contains("ghn/width_encoding = 0, this GHN has 1"));

  // A checkpoint of the GHN before either record (one node feature, linear) is refused.
  core::CheckpointWriter old_writer;
  for (const auto& [name, value] : ghn::checkpoint_header(tiny_linear, 3, 2, sizeof(double)))
    if (name != "width_encoding" && name != "node_features")
      old_writer.add_int("ghn/" + name, value);
  old_writer.add_params("ghn/params", linear);
  CHECK_THROWS_WITH(reloaded.load(core::CheckpointReader(old_writer.image(), "old"), "ghn"),
                    Catch::Contains("ghn/node_features = 1, this GHN has 2"));
}

TEST_CASE("each corrupted record of a GHN checkpoint is refused, the GHN unchanged", "[ghn]") {
  Rng rng{21}, other_rng{22};
  ghn::GraphHyperNetwork<float, tiny> source(18, 4, rng), target(18, 4, other_rng);
  auto image_of = [](const ghn::GraphHyperNetwork<float, tiny>& ghn) {
    core::CheckpointWriter writer;
    ghn.save(writer, "ghn");
    return writer.image();
  };
  const auto good = image_of(source);
  const int refused = nasrl_test::check_refused_loads_change_nothing(
      good, [&] { return image_of(target); },
      [&](const core::CheckpointReader& reader) { target.load(reader, "ghn"); });
  REQUIRE(refused ==
          3 * static_cast<int>(core::CheckpointReader(good, "good").record_names().size()));
  target.load(core::CheckpointReader(good, "good"), "ghn");
  REQUIRE(image_of(target) == good);
}

#include <array>
#include <catch2/catch.hpp>
#include <nasrl/arch/architecture.hpp>
#include <nasrl/arch/sampler.hpp>
#include <nasrl/arch/search_space.hpp>
#include <numeric>
#include <set>

using namespace nasrl;
using arch::Architecture;
using arch::SearchSpace;

TEST_CASE("Architecture text form and parameter count", "[arch]") {
  const Architecture a{128, 32, 32};
  CHECK(a.to_string() == "128-32-32");
  CHECK(a.depth() == 3);
  CHECK(Architecture::parse("128-32-32") == a);
  CHECK(Architecture::parse("linear") == Architecture{});
  CHECK(Architecture{}.to_string() == "linear");
  // 18 -> 64 -> 64 -> 4: 19*64 + 65*64 + 65*4
  CHECK(Architecture{64, 64}.num_params(18, 4) == 1216 + 4160 + 260);
  // 18 -> 4 -> 4: 19*4 + 5*4
  CHECK(Architecture{4}.num_params(18, 4) == 96);
  // linear policy 3 -> 2: 4*2
  CHECK(Architecture{}.num_params(3, 2) == 8);
  CHECK(Architecture{256, 256, 256, 256}.num_params(18, 4) == 19 * 256 + 3 * 257 * 256 + 257 * 4);
  CHECK_THROWS_WITH(Architecture({4, 0}), Catch::Contains("width #1 is 0"));
}

TEST_CASE("Architecture::parse names the offending token", "[arch]") {
  using Catch::Contains;
  CHECK_THROWS_AS(Architecture::parse(""), Error);
  CHECK_THROWS_WITH(Architecture::parse(""), Contains("empty text"));
  CHECK_THROWS_WITH(Architecture::parse("64-abc"), Contains("token \"abc\""));
  CHECK_THROWS_WITH(Architecture::parse("64-3x"), Contains("token \"3x\""));
  CHECK_THROWS_WITH(Architecture::parse("64-0"), Contains("width \"0\"") && Contains("zero"));
  CHECK_THROWS_WITH(Architecture::parse("-4"), Contains("empty width at character 0"));
  CHECK_THROWS_WITH(Architecture::parse("64--4"), Contains("empty width at character 3"));
  CHECK_THROWS_WITH(Architecture::parse("64-"), Contains("empty width"));
  CHECK_THROWS_WITH(Architecture::parse("99999999999999999999"), Contains("too large"));
  CHECK_THROWS_WITH(Architecture::parse(" 64"), Contains("token \" 64\""));

  const auto space = SearchSpace::mlp();
  CHECK(Architecture::parse("256-4-8-16", space) == Architecture{256, 4, 8, 16});
  CHECK_THROWS_WITH(Architecture::parse("4-4-4-4-4", space),
                    Contains("5 hidden layers, too deep") && Contains("at most 4"));
  CHECK_THROWS_WITH(Architecture::parse("512", space), Contains("width 512"));
  CHECK_THROWS_WITH(Architecture::parse("5-4", space), Contains("\"5-4\" is not in the search"));
}

TEST_CASE("the default search space holds 2800 architectures ordered by size", "[arch]") {
  const auto space = SearchSpace::mlp();
  REQUIRE(space.size() == 2800);
  CHECK(space.max_depth() == 4);
  CHECK(space.min_depth() == 1);
  CHECK(space.max_width() == 256);
  CHECK(space[0] == Architecture{4});
  CHECK(space[space.size() - 1] == Architecture{256, 256, 256, 256});
  std::set<std::string> texts;
  for (std::size_t i = 0; i < space.size(); ++i) {
    const Architecture& a = space.at(i);
    texts.insert(a.to_string());
    CHECK(space.index_of(a) == i);
    CHECK(space.index_of(Architecture::parse(a.to_string())) == i);
    if (i > 0) CHECK(space[i - 1].num_params(1, 1) <= a.num_params(1, 1));
  }
  CHECK(texts.size() == 2800);
  CHECK_THROWS_WITH(space.at(2800), Catch::Contains("index 2800 out of range"));
  CHECK_THROWS_WITH(space.index_of(Architecture{5}), Catch::Contains("\"5\" is not in"));
  CHECK_FALSE(space.contains(Architecture{4, 4, 4, 4, 4}));

  std::size_t count = 0;
  for (const auto& a : space) count += a.depth() == 2 ? 1 : 0;
  CHECK(count == 49);
}

TEST_CASE("search spaces can be ordered by a task's size, listed or filtered", "[arch]") {
  const auto by_task = SearchSpace::mlp({4, 8, 16, 32, 64, 128, 256}, 4, 1, {18, 4});
  REQUIRE(by_task.size() == 2800);
  for (std::size_t i = 1; i < by_task.size(); ++i)
    REQUIRE(by_task[i - 1].num_params(18, 4) <= by_task[i].num_params(18, 4));
  // with 18 inputs the 4-4 chain is cheaper than a single width-8 layer; with 1 input it is not
  CHECK(by_task.index_of(Architecture{4, 4}) < by_task.index_of(Architecture{8}));
  CHECK(SearchSpace::mlp().index_of(Architecture{4, 4}) > SearchSpace::mlp().index_of({8}));

  const auto small = SearchSpace::mlp({16, 8}, 2, 2);
  REQUIRE(small.size() == 4);
  CHECK(small[0] == Architecture{8, 8});
  CHECK(small.min_depth() == 2);
  CHECK_THROWS_WITH(SearchSpace::mlp({8, 8}), Catch::Contains("width 8 is listed twice"));
  CHECK_THROWS_WITH(SearchSpace::mlp({8}, 1, 2), Catch::Contains("depths 2..1"));

  const auto list = SearchSpace::from_list({{64, 64}, {4}, {256, 8}});
  CHECK(list[0] == Architecture{64, 64});
  CHECK(list.index_of({256, 8}) == 2);
  CHECK(list.max_depth() == 2);
  CHECK_THROWS_WITH(SearchSpace::from_list({{4}, {8}, {4}}),
                    Catch::Contains("\"4\" appears twice (indices 0 and 2)"));

  const auto narrow = SearchSpace::mlp().filtered(
      [](const Architecture& a) { return a.num_params(18, 4) <= 1000; });
  CHECK(narrow.size() > 0);
  CHECK(narrow.size() < 2800);
  for (const auto& a : narrow) CHECK(a.num_params(18, 4) <= 1000);
  CHECK_THROWS_WITH(SearchSpace::mlp().filtered([](const Architecture&) { return false; }),
                    Catch::Contains("no architectures"));
}

static std::vector<Index> widths_up_to(Index n) {
  std::vector<Index> widths(static_cast<std::size_t>(n));
  std::iota(widths.begin(), widths.end(), Index{1});
  return widths;
}

TEST_CASE("SearchSpace::mlp refuses spaces that would exhaust memory, naming the bound", "[arch]") {
  // 7 widths to depth 16: 3.9e13 architectures; refused before enumerating any.
  CHECK_THROWS_WITH(SearchSpace::mlp({4, 8, 16, 32, 64, 128, 256}, 16),
                    "SearchSpace::mlp: 7 widths at depths 1..16 give more than 1000000 "
                    "architectures, the bound SearchSpace::max_mlp_size");
  CHECK_THROWS_WITH(SearchSpace::mlp(widths_up_to(1000), 2),
                    Catch::Contains("1000 widths at depths 1..2"));
  // Widths whose products overflow num_params, or a policy of 2^40 parameters.
  CHECK_THROWS_WITH(SearchSpace::mlp({Index{1} << 40}),
                    Catch::Contains("width 1099511627776 is too large, expected at most 1048576"));
  CHECK_THROWS_WITH(SearchSpace::mlp({Index{1} << 20}, 2),
                    "SearchSpace::mlp: architecture 1048576-1048576 has 1099515822081 parameters "
                    "for 1 inputs and 1 outputs, expected at most 268435456 "
                    "(SearchSpace::max_mlp_params)");
  CHECK_THROWS_WITH(SearchSpace::mlp({4}, 1, 0, {.obs_dim = 1 << 20, .act_dim = 1 << 20}),
                    Catch::Contains("architecture linear has 1099512676352 parameters"));
  CHECK_THROWS_WITH(SearchSpace::mlp({4}, 1, 1, {.obs_dim = Index{1} << 40, .act_dim = 1}),
                    Catch::Contains("ParamOrder obs_dim 1099511627776 and act_dim 1, expected at "
                                    "most 1048576 each"));
  CHECK(SearchSpace::mlp({Index{1} << 13}, 4).size() == 4);  // 3 * 8193 * 8192 + ... parameters
}

// Slow (some seconds, 160 MB): 1000^2 architectures enumerated and sorted.
TEST_CASE("SearchSpace::mlp enumerates a space of max_mlp_size architectures", "[arch][slow]") {
  CHECK(SearchSpace::mlp(widths_up_to(1000), 2, 2).size() == SearchSpace::max_mlp_size);
}

TEST_CASE("the uniform sampler draws without replacement", "[arch][sampler]") {
  const auto space = SearchSpace::mlp();
  arch::UniformSampler sampler(space);
  core::Rng rng{1};
  std::vector<int> hits(space.size(), 0);
  for (int call = 0; call < 2000; ++call) {
    const auto picked = sampler.sample(rng, 16);
    REQUIRE(picked.size() == 16);
    REQUIRE(std::set<std::size_t>(picked.begin(), picked.end()).size() == 16);
    for (auto i : picked) ++hits[i];
  }
  // 32 000 draws over 2800 architectures: depth 4 holds 2401/2800 of the mass
  int depth4 = 0;
  for (std::size_t i = 0; i < space.size(); ++i) depth4 += space[i].depth() == 4 ? hits[i] : 0;
  CHECK(depth4 / 32000.0 == Approx(2401.0 / 2800).margin(0.01));
  const auto all = sampler.sample(rng, space.size());
  CHECK(std::set<std::size_t>(all.begin(), all.end()).size() == 2800);
  CHECK_THROWS_WITH(sampler.sample(rng, 2801), Catch::Contains("asked for 2801 distinct"));
}

TEST_CASE("the biased sampler gives each depth a quarter of the draws", "[arch][sampler]") {
  const auto space = SearchSpace::mlp();
  arch::BiasedSampler sampler(space);
  REQUIRE(sampler.num_depths() == 4);
  core::Rng rng{2};
  std::array<int, 5> per_depth{};
  const int calls = 6250;  // 100 000 draws
  for (int call = 0; call < calls; ++call) {
    const auto picked = sampler.sample(rng, 16);
    REQUIRE(std::set<std::size_t>(picked.begin(), picked.end()).size() == 16);
    for (auto i : picked) ++per_depth[static_cast<std::size_t>(space[i].depth())];
  }
  for (int depth = 1; depth <= 4; ++depth) {
    INFO("depth " << depth);
    CHECK(per_depth[static_cast<std::size_t>(depth)] / 100000.0 == Approx(0.25).margin(0.01));
  }
  // asking for more than one depth holds still returns distinct architectures
  const auto many = sampler.sample(rng, 100);
  CHECK(std::set<std::size_t>(many.begin(), many.end()).size() == 100);
}

TEST_CASE("the sequential sampler cycles through a shuffled list", "[arch][sampler]") {
  const auto space = SearchSpace::mlp({4, 8, 16}, 2);  // 12 architectures
  arch::SequentialSampler sampler(space);
  core::Rng rng{3};
  const auto first = sampler.sample(rng, 12);
  CHECK(std::set<std::size_t>(first.begin(), first.end()).size() == 12);
  std::vector<std::size_t> identity(12);
  for (std::size_t i = 0; i < 12; ++i) identity[i] = i;
  CHECK(first != identity);
  std::multiset<std::size_t> two_cycles;
  for (int call = 0; call < 6; ++call)
    for (auto i : sampler.sample(rng, 4)) two_cycles.insert(i);
  for (std::size_t i = 0; i < 12; ++i) CHECK(two_cycles.count(i) == 2);
}

TEST_CASE("samplers are reproducible and selectable at run time", "[arch][sampler]") {
  const auto space = SearchSpace::mlp();
  for (auto mode :
       {arch::SamplingMode::uniform, arch::SamplingMode::biased, arch::SamplingMode::sequential}) {
    arch::Sampler a(mode, space), b(mode, space);
    core::Rng ra{9}, rb{9};
    CHECK(a.sample(ra, 8) == b.sample(rb, 8));
  }
  CHECK(arch::parse_sampling_mode("biased") == arch::SamplingMode::biased);
  CHECK_THROWS_WITH(arch::parse_sampling_mode("greedy"), Catch::Contains("\"greedy\""));
}

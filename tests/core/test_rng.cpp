#include <catch2/catch.hpp>
#include <nasrl/core/rng.hpp>
#include <vector>

using nasrl::core::Rng;

TEST_CASE("same seed gives the same stream", "[rng]") {
  Rng a{123}, b{123}, c{124};
  for (int i = 0; i < 100; ++i) {
    const auto x = a.next_u64();
    REQUIRE(x == b.next_u64());
    (void)c;
  }
  REQUIRE(Rng{123}.next_u64() != Rng{124}.next_u64());
}

TEST_CASE("split streams are reproducible, distinct and leave the parent untouched", "[rng]") {
  const Rng parent{9};
  const Rng before = parent;
  Rng s0 = parent.split(0), s1 = parent.split(1), s0_again = parent.split(0);
  REQUIRE(parent == before);
  REQUIRE(s0.next_u64() == s0_again.next_u64());
  REQUIRE(parent.split(0).next_u64() != s1.next_u64());
}

TEST_CASE("state round trip continues the stream exactly", "[rng]") {
  Rng rng{5};
  for (int i = 0; i < 10; ++i) rng.normal();
  const auto saved = rng.state();
  std::vector<double> expected;
  for (int i = 0; i < 10; ++i) expected.push_back(rng.normal());
  Rng restored{0};
  restored.set_state(saved);
  for (double value : expected) REQUIRE(restored.normal() == value);
  REQUIRE_THROWS_WITH(restored.set_state({}), Catch::Contains("all-zero"));
}

TEST_CASE("uniform, integer and normal draws have the right moments", "[rng]") {
  Rng rng{77};
  const int n = 200000;
  double sum = 0, sum_normal = 0, sum_normal_sq = 0;
  std::vector<int> counts(5, 0);
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform();
    REQUIRE((u >= 0.0 && u < 1.0));
    sum += u;
    ++counts[rng.uniform_int(5)];
    const double z = rng.normal();
    sum_normal += z;
    sum_normal_sq += z * z;
  }
  CHECK(sum / n == Approx(0.5).margin(0.005));
  CHECK(sum_normal / n == Approx(0.0).margin(0.01));
  CHECK(sum_normal_sq / n == Approx(1.0).margin(0.01));
  for (int count : counts) CHECK(count / double(n) == Approx(0.2).margin(0.005));
  REQUIRE_THROWS_WITH(rng.uniform_int(0), Catch::Contains("n = 0"));
}

TEST_CASE("shuffle is a reproducible permutation", "[rng]") {
  std::vector<int> a{0, 1, 2, 3, 4, 5, 6, 7}, b = a;
  Rng r1{3}, r2{3};
  r1.shuffle(a.begin(), a.end());
  r2.shuffle(b.begin(), b.end());
  REQUIRE(a == b);
  std::vector<int> sorted = a;
  std::sort(sorted.begin(), sorted.end());
  REQUIRE(sorted == std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7});
}

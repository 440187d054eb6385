#include <catch2/catch.hpp>
#include <nasrl/core/thread_pool.hpp>
#include <stdexcept>
#include <vector>

using nasrl::core::ThreadPool;

TEST_CASE("parallel_for runs every index exactly once, many times over", "[thread_pool]") {
  for (int threads : {1, 2, 3}) {
    ThreadPool pool(threads);
    REQUIRE(pool.size() == threads);
    for (int round = 0; round < 200; ++round) {
      std::vector<int> hits(37, 0);
      pool.parallel_for(hits.size(), [&](std::size_t i) { ++hits[i]; });
      for (int h : hits) REQUIRE(h == 1);
    }
  }
}

TEST_CASE("parallel_for rethrows the lowest failing index on the caller", "[thread_pool]") {
  ThreadPool pool(2);
  REQUIRE_THROWS_WITH(pool.parallel_for(10,
                                        [](std::size_t i) {
                                          if (i == 3 || i == 7)
                                            throw std::runtime_error("task " + std::to_string(i));
                                        }),
                      "task 3");
  int calls = 0;
  pool.parallel_for(1, [&](std::size_t) { ++calls; });  // still usable afterwards
  REQUIRE(calls == 1);
  REQUIRE_THROWS_WITH(ThreadPool(0), Catch::Contains("threads = 0"));
}

#include <atomic>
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

namespace {
// 1e-30f * 1e-10f is subnormal (below FLT_MIN ~ 1.2e-38); volatile keeps it a run-time product.
float tiny_product() {
  volatile float a = 1e-30f;
  volatile float b = 1e-10f;
  return a * b;
}
}  // namespace

TEST_CASE("a flushing pool runs every task with subnormals as zero, then restores the caller",
          "[thread_pool]") {
  bool supported = false;
  {
    const nasrl::core::FlushDenormals flush;
    supported = nasrl::core::FlushDenormals::active();
  }
  if (!supported) return;  // the platform has no such mode
  REQUIRE(tiny_product() > 0.0f);
  for (int threads : {1, 2, 3}) {
    ThreadPool pool(threads, nasrl::core::Denormals::flush);
    std::vector<float> products(16, -1.0f);
    pool.parallel_for(products.size(), [&](std::size_t i) { products[i] = tiny_product(); });
    for (float p : products) REQUIRE(p == 0.0f);
    REQUIRE(tiny_product() > 0.0f);  // the caller's mode is back
  }
  ThreadPool keeping(2);
  std::vector<float> products(4, 0.0f);
  keeping.parallel_for(products.size(), [&](std::size_t i) { products[i] = tiny_product(); });
  for (float p : products) REQUIRE(p > 0.0f);
}

TEST_CASE("KeepDenormals restores gradual underflow on a flushing pool's threads, for its scope",
          "[thread_pool]") {
  bool supported = false;
  {
    const nasrl::core::FlushDenormals flush;
    supported = nasrl::core::FlushDenormals::active();
  }
  if (!supported) return;
  ThreadPool pool(2, nasrl::core::Denormals::flush);
  std::vector<float> kept(8, 0.0f), flushed(8, -1.0f);
  pool.parallel_for(kept.size(), [&](std::size_t i) {
    {
      const nasrl::core::KeepDenormals keep;
      kept[i] = tiny_product();
    }
    flushed[i] = tiny_product();  // the pool's mode again after the scope
  });
  for (float p : kept) REQUIRE(p > 0.0f);
  for (float p : flushed) REQUIRE(p == 0.0f);
  {
    const nasrl::core::KeepDenormals keep;  // on a thread that keeps them already: no change
    REQUIRE(tiny_product() > 0.0f);
  }
  REQUIRE(tiny_product() > 0.0f);
}

TEST_CASE("parallel_chunks covers every index once, in chunks of at least min_chunk",
          "[thread_pool]") {
  for (int threads : {1, 2, 3}) {
    ThreadPool pool(threads);
    // Counts that change from call to call: a late worker must never cut one call's range with
    // another call's count.
    for (int round = 0; round < 300; ++round) {
      const nasrl::Index count = 1 + (round * 37) % 97;
      const nasrl::Index min_chunk = 1 + round % 5;
      std::vector<int> hits(static_cast<std::size_t>(count), 0);
      std::vector<nasrl::Index> short_chunks(static_cast<std::size_t>(threads), 0);
      std::atomic<bool> bad_chunk{false};  // Catch's REQUIRE is for the test's own thread only
      const nasrl::Index own = pool.parallel_chunks(
          count, min_chunk, [&](nasrl::Index begin, nasrl::Index end, int slot) {
            if (slot < 0 || slot >= threads || begin >= end || begin < 0 || end > count) {
              bad_chunk = true;
              return;
            }
            if (end - begin < min_chunk) ++short_chunks[static_cast<std::size_t>(slot)];
            for (nasrl::Index i = begin; i < end; ++i) ++hits[static_cast<std::size_t>(i)];
          });
      REQUIRE_FALSE(bad_chunk);
      for (int h : hits) REQUIRE(h == 1);
      REQUIRE(own >= 0);
      REQUIRE(own <= count);
      // Only a segment's last chunk may be shorter than min_chunk.
      nasrl::Index shorter = 0;
      for (nasrl::Index s : short_chunks) shorter += s;
      REQUIRE(shorter <= threads);
    }
  }
}

// Proves that VecEnv::step allocates nothing once constructed and reset. Counts every global
// operator new in this test executable (Eigen's fixed-size temporaries use none; the buffers
// are sized in the constructor). Backed by malloc, so free() is the matching release.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#include <atomic>
#include <cstdlib>
#include <new>

namespace {
std::atomic<long> operator_new_calls{0};
}  // namespace

void* operator new(std::size_t size) {
  ++operator_new_calls;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  return operator new(size);
}
// The nothrow forms too, or memory from the runtime's nothrow new reaches the replaced delete
// (AddressSanitizer: alloc-dealloc-mismatch).
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  ++operator_new_calls;
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept {
  return operator new(size, tag);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}

#include <catch2/catch.hpp>
#include <nasrl/env/pendulum.hpp>
#include <nasrl/env/vec_env.hpp>

using namespace nasrl;

TEST_CASE("VecEnv::step allocates nothing, across auto-resets", "[env][vec_env][alloc]") {
  for (int threads : {1, 2}) {
    env::VecEnv<env::Pendulum> envs(16, 5, threads);
    envs.reset();
    const Matrix<double, 1, Dynamic> actions = Matrix<double, 1, Dynamic>::Constant(1, 16, -0.4);
    envs.step(actions);
    const long before = operator_new_calls.load();
    for (int t = 0; t < 300; ++t) envs.step(actions);  // episodes end at step 200
    const long allocations = operator_new_calls.load() - before;
    CHECK(allocations == 0);
    CHECK(envs.take_finished_episodes().size() == 16);
  }
}

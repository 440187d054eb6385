#pragma once
// Replaces every form of the global operator new/delete with malloc/free plus a counter, for
// the allocation tests. Include it in exactly one translation unit of a test executable. All
// forms, the nothrow ones included: otherwise memory from the runtime's nothrow new reaches the
// replaced delete (AddressSanitizer reports an alloc-dealloc mismatch).
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"  // free() is the matching release

#include <atomic>
#include <cstdlib>
#include <new>

inline std::atomic<long> operator_new_calls{0};

void* operator new(std::size_t size) {
  ++operator_new_calls;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  return operator new(size);
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  ++operator_new_calls;
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept {
  return operator new(size, tag);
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
void operator delete(void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}

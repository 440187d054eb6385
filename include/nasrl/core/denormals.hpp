#pragma once
// FlushDenormals: while it lives, the calling thread's floating-point unit treats subnormal
// inputs and results as zero (x86 MXCSR FTZ and DAZ; AArch64 FPCR.FZ; elsewhere no change), and
// the previous mode is restored after. Arithmetic on subnormal numbers takes a microcode path on
// x86 that is ~100x slower: Adam moments decaying geometrically under zero gradients, and squares
// of tiny gradients, reach that range. TensorFlow's op threads run in the same mode.
// KeepDenormals is the opposite (IEEE gradual underflow while it lives), for work that must give
// the same results on a flushing pool's threads as on any other thread (the envs' physics).

#include <cstdint>

#if defined(__SSE__) || defined(__x86_64__) || defined(_M_X64)
#include <xmmintrin.h>
#define NASRL_DENORMALS_X86 1
#endif

namespace nasrl::core {

namespace detail {

struct FloatingPointMode {
#if defined(NASRL_DENORMALS_X86)
  static constexpr std::uint64_t flush_bits = 0x8040;  // FTZ (bit 15) | DAZ (bit 6)
  static std::uint64_t read() {
    return _mm_getcsr();
  }
  static void write(std::uint64_t mode) {
    _mm_setcsr(static_cast<unsigned>(mode));
  }
#elif defined(__aarch64__)
  static constexpr std::uint64_t flush_bits = std::uint64_t{1} << 24;  // FPCR.FZ
  static std::uint64_t read() {
    std::uint64_t mode;
    asm volatile("mrs %0, fpcr" : "=r"(mode));
    return mode;
  }
  static void write(std::uint64_t mode) {
    asm volatile("msr fpcr, %0" : : "r"(mode));
  }
#else
  static constexpr std::uint64_t flush_bits = 0;
  static std::uint64_t read() {
    return 0;
  }
  static void write(std::uint64_t) {}
#endif
};

// Sets or clears the flush bits while it lives (writes the control register only when that
// changes it: a write costs more than a read).
template <bool Flush>
class DenormalModeGuard {
 public:
  DenormalModeGuard() : saved_(FloatingPointMode::read()) {
    using M = FloatingPointMode;
    const std::uint64_t wanted = Flush ? (saved_ | M::flush_bits) : (saved_ & ~M::flush_bits);
    changed_ = wanted != saved_;
    if (changed_) M::write(wanted);
  }
  ~DenormalModeGuard() {
    if (changed_) FloatingPointMode::write(saved_);
  }
  DenormalModeGuard(const DenormalModeGuard&) = delete;
  DenormalModeGuard& operator=(const DenormalModeGuard&) = delete;

 private:
  std::uint64_t saved_;
  bool changed_ = false;
};

}  // namespace detail

class FlushDenormals : public detail::DenormalModeGuard<true> {
 public:
  // Whether the calling thread flushes now (false where the platform has no such mode).
  [[nodiscard]] static bool active() {
    using M = detail::FloatingPointMode;
    return M::flush_bits != 0 && (M::read() & M::flush_bits) == M::flush_bits;
  }
};

class KeepDenormals : public detail::DenormalModeGuard<false> {};

}  // namespace nasrl::core

// The calling thread's floating-point control state (x86 MXCSR: flush-to-zero,
// denormals-are-zero, rounding), saved and restored by scope. Code that computes with
// denormals flushed (the network, as the `slowfeat` program runs it) can then run inside a
// process whose other code expects IEEE defaults (Python and numpy), and worker threads can
// compute in exactly the caller's mode so that results never depend on which thread ran them.
#pragma once

#include <cstdint>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

#include "slowfeat/core/fpu.h"

namespace sf {
namespace host {

using FpMode = uint32_t;

#if defined(__x86_64__) || defined(__i386__)
inline FpMode fp_mode() { return _mm_getcsr(); }
inline void set_fp_mode(FpMode mode) { _mm_setcsr(mode); }
#else
// Other hosts: no control state is carried (sf::enable_flush_to_zero is a no-op there too).
inline FpMode fp_mode() { return 0; }
inline void set_fp_mode(FpMode) {}
#endif

// Sets `mode` for the scope, then restores what was there.
class ScopedFpMode {
 public:
  explicit ScopedFpMode(FpMode mode) : saved_(fp_mode()) { set_fp_mode(mode); }
  ~ScopedFpMode() { set_fp_mode(saved_); }
  ScopedFpMode(const ScopedFpMode&) = delete;
  ScopedFpMode& operator=(const ScopedFpMode&) = delete;

 private:
  FpMode saved_;
};

// Flush-to-zero for the scope (sf::enable_flush_to_zero), then the previous mode again.
class ScopedFlushToZero {
 public:
  ScopedFlushToZero() : saved_(fp_mode()) { enable_flush_to_zero(); }
  ~ScopedFlushToZero() { set_fp_mode(saved_); }
  ScopedFlushToZero(const ScopedFlushToZero&) = delete;
  ScopedFlushToZero& operator=(const ScopedFlushToZero&) = delete;

 private:
  FpMode saved_;
};

}  // namespace host
}  // namespace sf

#include "slowfeat/core/fpu.h"

#include <cstdint>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace sf {

#if defined(__x86_64__) || defined(__i386__)
namespace {
constexpr unsigned kFtz = 1u << 15;  // MXCSR.FZ
constexpr unsigned kDaz = 1u << 6;   // MXCSR.DAZ
}  // namespace
void enable_flush_to_zero() { _mm_setcsr(_mm_getcsr() | kFtz | kDaz); }
bool flush_to_zero_enabled() { return (_mm_getcsr() & (kFtz | kDaz)) == (kFtz | kDaz); }
#elif defined(__ARM_FP)
namespace {
constexpr uint32_t kFz = 1u << 24;  // FPSCR.FZ (flushes inputs and outputs)
}  // namespace
void enable_flush_to_zero() {
  uint32_t fpscr;
  __asm__ volatile("vmrs %0, fpscr" : "=r"(fpscr));
  fpscr |= kFz;
  __asm__ volatile("vmsr fpscr, %0" : : "r"(fpscr));
}
bool flush_to_zero_enabled() {
  uint32_t fpscr;
  __asm__ volatile("vmrs %0, fpscr" : "=r"(fpscr));
  return (fpscr & kFz) != 0;
}
#else
void enable_flush_to_zero() {}
bool flush_to_zero_enabled() { return false; }
#endif

}  // namespace sf

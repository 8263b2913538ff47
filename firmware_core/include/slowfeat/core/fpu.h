// Floating-point mode: flush denormals to zero. Adam moments and small gradients decay into
// the denormal range, where x86 and Cortex-M both fall into slow paths (x86: ~100x per op);
// every training entry point calls this once. It changes results only below ~1e-38.
#pragma once

namespace sf {

// Sets flush-to-zero and denormals-are-zero for the calling thread (x86 MXCSR, ARM FPSCR.FZ).
void enable_flush_to_zero();
// True when the calling thread flushes denormals (for tests).
bool flush_to_zero_enabled();

}  // namespace sf

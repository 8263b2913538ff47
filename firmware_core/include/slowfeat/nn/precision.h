// Arithmetic precision of the learner's products (docs/network.md, "bf16 training").
//
//   fp32  every product in float32 (the default; all golden tests run it)
//   bf16  the convolution and fc1 products (forward and backward) take bf16 operands and
//         accumulate in float32 (AVX512-BF16 VDPBF16PS); master weights, gradients, Adam
//         moments, the loss and the targets stay float32: the standard mixed-precision recipe
//
// bf16 exists on x86-64 hosts only: its kernels are compiled when the compiler can target
// AVX512-BF16 (SF_NN_BF16) and run when the CPU has it, which is checked at run time
// (precision_supported), so one binary refuses bf16 with a clear message on other hosts.
#pragma once

#include <cstdint>

#include "slowfeat/core/status.h"

// 1 when this build contains the bf16 kernels (x86-64 with GCC >= 10: the kernels are
// compiled with a target pragma, whatever -march the rest of the build uses).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 10
#define SF_NN_BF16 1
#else
#define SF_NN_BF16 0
#endif

namespace sf {
namespace nn {

enum class Precision : uint8_t { kF32 = 0, kBf16 = 1 };

// "fp32" / "bf16" (the spelling of the --precision flag and of checkpoints); "unknown" for
// any other value.
const char* precision_name(Precision p);
// Parses "fp32" or "bf16"; false (and `out` untouched) for anything else.
bool parse_precision(const char* text, Precision& out);

// What the bf16 kernels need from the CPU and the operating system.
struct CpuFeatures {
  bool avx512f = false;
  bool avx512bw = false;
  bool avx512vl = false;
  bool avx512dq = false;
  bool avx512bf16 = false;
  bool os_saves_zmm = false;  // XCR0 enables the opmask and the 512-bit register state
};

// CPUID / XGETBV of the calling host (all false off x86-64).
CpuFeatures detect_cpu_features();

// ok, or why `p` cannot run on a host with `cpu`: this build has no bf16 kernels, or the
// CPU (or OS) lacks AVX512-BF16, or `p` is neither precision (kInvalidArgument each). fp32
// is always supported.
Status precision_supported(Precision p, const CpuFeatures& cpu);
// The same for this host (CPUID at each call: it is called at init, not per step).
Status precision_supported(Precision p);

// The instruction set the float32 kernels (src/nn, compiled for SLOWFEAT_NN_ARCH) were built
// for: "avx512f", "avx2+fma", "x86-64" (baseline SSE2), "arm" or "other". Products sum in a
// different order in each, so a float model's greedy actions (and a protocol result) are
// reproducible bit for bit between builds with the same answer only; run.json records it.
const char* float_kernels_isa();

}  // namespace nn
}  // namespace sf

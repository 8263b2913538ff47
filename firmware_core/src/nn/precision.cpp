#include "slowfeat/nn/precision.h"

#include <cstring>

#if defined(__x86_64__)
#include <cpuid.h>
#endif

namespace sf {
namespace nn {

const char* precision_name(Precision p) {
  switch (p) {
    case Precision::kF32: return "fp32";
    case Precision::kBf16: return "bf16";
  }
  return "unknown";  // as status_code_name / dtype_name / kernel_path_name
}

bool parse_precision(const char* text, Precision& out) {
  if (text == nullptr) return false;
  if (std::strcmp(text, "fp32") == 0) {
    out = Precision::kF32;
    return true;
  }
  if (std::strcmp(text, "bf16") == 0) {
    out = Precision::kBf16;
    return true;
  }
  return false;
}

CpuFeatures detect_cpu_features() {
  CpuFeatures f;
#if defined(__x86_64__)
  unsigned a = 0, b = 0, c = 0, d = 0;
  if (__get_cpuid_max(0, nullptr) < 7) return f;
  __cpuid(1, a, b, c, d);
  const bool osxsave = (c & (1u << 27)) != 0;
  if (osxsave) {
    unsigned lo, hi;
    __asm__("xgetbv" : "=a"(lo), "=d"(hi) : "c"(0));
    // XMM, YMM, opmask, upper halves of ZMM0-15, ZMM16-31.
    f.os_saves_zmm = (lo & 0xe6u) == 0xe6u;
  }
  __cpuid_count(7, 0, a, b, c, d);
  f.avx512f = (b & (1u << 16)) != 0;
  f.avx512dq = (b & (1u << 17)) != 0;
  f.avx512bw = (b & (1u << 30)) != 0;
  f.avx512vl = (b & (1u << 31)) != 0;
  const unsigned max_sub = a;
  if (max_sub >= 1) {
    __cpuid_count(7, 1, a, b, c, d);
    f.avx512bf16 = (a & (1u << 5)) != 0;
  }
#endif
  return f;
}

Status precision_supported(Precision p, const CpuFeatures& cpu) {
  if (p == Precision::kF32) return Status::ok();
  if (p != Precision::kBf16) return Status(StatusCode::kInvalidArgument, "precision: neither fp32 nor bf16");
  if (!SF_NN_BF16)
    return Status(StatusCode::kInvalidArgument,
                  "precision bf16: this build has no bf16 kernels (they exist for x86-64 hosts built with GCC >= 10); "
                  "use fp32");
  if (!(cpu.avx512f && cpu.avx512bw && cpu.avx512vl && cpu.avx512dq && cpu.os_saves_zmm))
    return Status(StatusCode::kInvalidArgument,
                  "precision bf16: this CPU (or OS) has no AVX-512 (F, BW, VL, DQ with ZMM state); use fp32");
  if (!cpu.avx512bf16)
    return Status(StatusCode::kInvalidArgument,
                  "precision bf16: this CPU has no AVX512-BF16 (VDPBF16PS), detected at run time; use fp32");
  return Status::ok();
}

Status precision_supported(Precision p) { return precision_supported(p, detect_cpu_features()); }

}  // namespace nn
}  // namespace sf

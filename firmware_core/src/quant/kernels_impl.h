// Internal: the per-path implementations behind kernels.h. Arguments are validated by the
// public entry points (kernels.cpp) before any of these runs.
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/quant/kernels.h"
#include "slowfeat/quant/requant.h"

namespace sf {
namespace quant {
namespace detail {

// Output rows in the order asked for: row(i) for i in [0, n).
inline uint32_t row_at(RowOrder order, uint32_t n, uint32_t i) { return order == RowOrder::kAscending ? i : n - 1 - i; }

// Requantise, add the zero point, clamp: the one output rule of every path.
inline int8_t requantize_output(int32_t acc, int32_t multiplier, int32_t shift, const S8Params& p) {
  return static_cast<int8_t>(clamp_i32(requantize(acc, multiplier, shift) + p.output_zero_point, p.act_min, p.act_max));
}

void conv2d_s8_portable(const ConvS8Dims& d, const S8Params& p, const PerChannel& q, const int8_t* input,
                        const int8_t* weights, const int32_t* bias, int8_t* output, void* scratch, RowOrder order);
// acc_out == nullptr: requantise into `output`; else write the raw accumulators.
void fully_connected_s8_portable(const FcS8Dims& d, const S8Params& p, const PerChannel& q, const int8_t* input,
                                 const int8_t* weights, const int32_t* bias, int8_t* output, int32_t* acc_out,
                                 void* scratch);

#if defined(__ARM_FEATURE_DSP)
void conv2d_s8_arm_dsp(const ConvS8Dims& d, const S8Params& p, const PerChannel& q, const int8_t* input,
                       const int8_t* weights, const int32_t* bias, int8_t* output, void* scratch, RowOrder order);
void fully_connected_s8_arm_dsp(const FcS8Dims& d, const S8Params& p, const PerChannel& q, const int8_t* input,
                                const int8_t* weights, const int32_t* bias, int8_t* output, int32_t* acc_out,
                                void* scratch);
#endif

// The one dispatch from a kernel path to its implementation (kernels.cpp), for the public
// entry points and the policy runner alike. Callers have checked the path is available
// (kernel_path_available); a path that is not compiled in runs the portable kernels.
void run_conv2d_s8(KernelPath path, const ConvS8Dims& d, const S8Params& p, const PerChannel& q, const int8_t* input,
                   const int8_t* weights, const int32_t* bias, int8_t* output, void* scratch, RowOrder order);
void run_fully_connected_s8(KernelPath path, const FcS8Dims& d, const S8Params& p, const PerChannel& q,
                            const int8_t* input, const int8_t* weights, const int32_t* bias, int8_t* output,
                            int32_t* acc_out, void* scratch);

// Defined in kernels_avx512.cpp; true when that file was compiled with AVX-512 VNNI.
bool avx512_vnni_compiled();
void conv2d_s8_avx512(const ConvS8Dims& d, const S8Params& p, const PerChannel& q, const int8_t* input,
                      const int8_t* weights, const int32_t* bias, int8_t* output, void* scratch, RowOrder order);
void fully_connected_s8_avx512(const FcS8Dims& d, const S8Params& p, const PerChannel& q, const int8_t* input,
                               const int8_t* weights, const int32_t* bias, int8_t* output, int32_t* acc_out,
                               void* scratch);

// Defined in kernels_avx2.cpp; true when that file was compiled with AVX2.
bool avx2_compiled();
void conv2d_s8_avx2(const ConvS8Dims& d, const S8Params& p, const PerChannel& q, const int8_t* input,
                    const int8_t* weights, const int32_t* bias, int8_t* output, void* scratch, RowOrder order);
void fully_connected_s8_avx2(const FcS8Dims& d, const S8Params& p, const PerChannel& q, const int8_t* input,
                             const int8_t* weights, const int32_t* bias, int8_t* output, int32_t* acc_out,
                             void* scratch);

}  // namespace detail
}  // namespace quant
}  // namespace sf

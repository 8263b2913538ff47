// int8 kernels, one function per operator and data type (the CMSIS-NN naming): conv2d_s8 and
// fully_connected_s8 (int8 in, int8 out, fused clamp/ReLU) and fully_connected_s8_s32 (int8 in,
// int32 accumulators out: the Q head, dequantised by the caller). Each has a *_scratch_bytes()
// companion that says how much scratch the caller must pass.
//
// Layouts (batch 1):
//   activations  HWC int8 (as the camera delivers frames); a flattened tensor is (h, w, c)
//   weights      int8, "k4-interleaved": [k_padded / 4][out_c][4], i.e. for every group of four
//                consecutive inputs k, the four weights of output 0, then output 1, ... Conv
//                inputs k run over (kh, kw, ci); fc inputs over the input vector. k_padded is k
//                rounded up to a multiple of 4, the padding weights are zero. One layout for every
//                path: VNNI loads 16 outputs x 4 inputs as one 64-byte vector, the DSP path loads
//                the 4 inputs of 2 or 4 adjacent outputs with one LDRD / two LDRDs.
//   bias         [out_c] int32 (see requant.h); multiplier / shift [out_c]
//
// Paths, bit-identical (the int32 accumulator is exact on every path and all of them requantise
// with requantize()): kPortable (plain loops the compiler vectorises), kArmDsp (Cortex-M4/M7
// DSP extension: SXTB16 + SMLAD dual 16-bit multiply-accumulates), kAvx512Vnni (host: VPDPBUSD),
// kAvx2 (hosts without VNNI: VPMADDWD on int16-widened operands).
// The plain functions use the best path compiled in; the *_with() forms pick one (tests,
// benchmarks) and return kInvalidArgument for a path this build lacks.
//
// Every entry point checks its arguments (null pointers, zero or inconsistent dims, zero points
// and clamps outside int8, shifts outside [-31, 30], scratch too small) before touching memory.
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/core/status.h"

namespace sf {
namespace quant {

enum class KernelPath : uint8_t { kPortable = 0, kArmDsp = 1, kAvx512Vnni = 2, kAvx2 = 3 };
const char* kernel_path_name(KernelPath p);  // "portable", "arm-dsp", "avx512-vnni", "avx2"
bool kernel_path_available(KernelPath p);
KernelPath best_kernel_path();
// Every path, compiled in or not (tests, tools and arena tables iterate over it).
inline constexpr KernelPath kKernelPaths[] = {KernelPath::kPortable, KernelPath::kArmDsp, KernelPath::kAvx512Vnni,
                                              KernelPath::kAvx2};

constexpr uint32_t pad4(uint32_t n) { return (n + 3u) & ~3u; }

// Accumulator range: with at most kMaxAccTerms products of |x - zp| <= 255 and |w| <= 127 and
// |bias| <= kMaxBiasMagnitude, every partial sum fits in int32 (65536 * 255 * 127 + 2^24 < 2^31).
constexpr uint32_t kMaxAccTerms = 65536;
constexpr int32_t kMaxBiasMagnitude = 1 << 24;

struct ConvS8Dims {
  uint32_t in_h = 0, in_w = 0, in_c = 0;
  uint32_t out_c = 0;
  uint32_t kernel = 3, stride = 2, pad = 1;

  constexpr uint32_t out_h() const { return (in_h + 2 * pad - kernel) / stride + 1; }
  constexpr uint32_t out_w() const { return (in_w + 2 * pad - kernel) / stride + 1; }
  constexpr uint32_t k() const { return kernel * kernel * in_c; }
  constexpr uint32_t k_padded() const { return pad4(k()); }
  constexpr size_t in_bytes() const { return static_cast<size_t>(in_h) * in_w * in_c; }
  constexpr size_t out_bytes() const { return static_cast<size_t>(out_h()) * out_w() * out_c; }
  constexpr size_t weight_bytes() const { return static_cast<size_t>(out_c) * k_padded(); }
  constexpr size_t macs() const { return static_cast<size_t>(out_h()) * out_w() * out_c * k(); }
};

struct FcS8Dims {
  uint32_t in = 0, out = 0;
  constexpr uint32_t in_padded() const { return pad4(in); }
  constexpr size_t weight_bytes() const { return static_cast<size_t>(out) * in_padded(); }
  constexpr size_t macs() const { return static_cast<size_t>(out) * in; }
};

// Zero points and clamp of one int8 operator (CMSIS-NN keeps offsets = -zero points; we keep
// the zero points themselves).
struct S8Params {
  int32_t input_zero_point = 0;
  int32_t output_zero_point = 0;
  int32_t act_min = -128;  // fused ReLU: the output zero point
  int32_t act_max = 127;
};

// Per-output-channel requantisation (cmsis_nn_per_channel_quant_params).
struct PerChannel {
  const int32_t* multiplier = nullptr;
  const int32_t* shift = nullptr;
};

// Order in which output rows are produced. A convolution may write its output over its own
// input when the arena plan (arena_plan.h) places them so: ascending when the output lies
// below the input, descending when above; rows are always complete before a dead input row
// is overwritten.
enum class RowOrder : uint8_t { kAscending = 0, kDescending = 1 };

// --- scratch sizes (bytes; alignment is the caller's: 8 bytes suffice) ---
// Chosen per path at compile time, so that the controller's arena is planned with its own.
constexpr uint32_t kConvDspColumns = 2;  // output pixels per partial im2col on the DSP path
constexpr uint32_t kConvVnniColumns = 8;
constexpr uint32_t kConvAvx2Columns = 4;
//   portable: one im2col column (int16) and the accumulators of one output pixel
//   arm-dsp:  kConvDspColumns im2col columns (int16, input zero point subtracted, the two
//             interleaved group by group) and one int8 column for inputs of 1-3 channels
//   vnni:     kConvVnniColumns im2col columns (uint8, input + 128) and the corrected biases
//   avx2:     kConvAvx2Columns im2col columns (int16, input zero point subtracted)
constexpr size_t conv2d_s8_scratch_bytes_for(KernelPath p, const ConvS8Dims& d) {
  return p == KernelPath::kArmDsp ? static_cast<size_t>(kConvDspColumns) * d.k_padded() * sizeof(int16_t) + d.k_padded()
         : p == KernelPath::kAvx512Vnni
             ? static_cast<size_t>(kConvVnniColumns) * d.k_padded() + static_cast<size_t>(d.out_c) * sizeof(int32_t)
         : p == KernelPath::kAvx2 ? static_cast<size_t>(kConvAvx2Columns) * d.k_padded() * sizeof(int16_t)
             : static_cast<size_t>(d.k_padded()) * sizeof(int16_t) + static_cast<size_t>(d.out_c) * sizeof(int32_t);
}
//   portable: the accumulators; arm-dsp: the input as int16 minus its zero point;
//   vnni: the input as uint8 (+ 128) and the accumulators; avx2: the input as int16 minus its zero point
constexpr size_t fully_connected_s8_scratch_bytes_for(KernelPath p, const FcS8Dims& d) {
  return p == KernelPath::kArmDsp || p == KernelPath::kAvx2 ? static_cast<size_t>(d.in_padded()) * sizeof(int16_t)
         : p == KernelPath::kAvx512Vnni ? static_cast<size_t>(d.in_padded()) + static_cast<size_t>(d.out) * sizeof(int32_t)
                                        : static_cast<size_t>(d.out) * sizeof(int32_t);
}

// Scratch of the path the plain functions use (best_kernel_path(); decided where the kernels
// are compiled, so not constexpr: a header cannot know the flags of the quant sources).
size_t conv2d_s8_scratch_bytes(const ConvS8Dims& d);
size_t fully_connected_s8_scratch_bytes(const FcS8Dims& d);
// Largest scratch any compiled path may need (what a host arena reserves).
constexpr size_t cmax_size(size_t a, size_t b) { return a > b ? a : b; }
constexpr size_t conv2d_s8_scratch_bytes_any(const ConvS8Dims& d) {
  size_t most = 0;
  for (KernelPath p : kKernelPaths) most = cmax_size(most, conv2d_s8_scratch_bytes_for(p, d));
  return most;
}
constexpr size_t fully_connected_s8_scratch_bytes_any(const FcS8Dims& d) {
  size_t most = 0;
  for (KernelPath p : kKernelPaths) most = cmax_size(most, fully_connected_s8_scratch_bytes_for(p, d));
  return most;
}

// --- operators ---
// output[oh][ow][oc] = clamp(requantize(bias[oc] + sum_k (in - in_zp) * w[oc][k]) + out_zp).
// `input` and `output` may overlap only as arena_plan.h allows for `order`.
Status conv2d_s8(const ConvS8Dims& d, const S8Params& p, const PerChannel& q, const int8_t* input,
                 const int8_t* weights, const int32_t* bias, int8_t* output, void* scratch, size_t scratch_bytes,
                 RowOrder order = RowOrder::kAscending);
Status conv2d_s8_with(KernelPath path, const ConvS8Dims& d, const S8Params& p, const PerChannel& q,
                      const int8_t* input, const int8_t* weights, const int32_t* bias, int8_t* output, void* scratch,
                      size_t scratch_bytes, RowOrder order = RowOrder::kAscending);

// output[o] = clamp(requantize(bias[o] + sum_i (in[i] - in_zp) * w[o][i]) + out_zp).
// `input` and `output` must not overlap.
Status fully_connected_s8(const FcS8Dims& d, const S8Params& p, const PerChannel& q, const int8_t* input,
                          const int8_t* weights, const int32_t* bias, int8_t* output, void* scratch,
                          size_t scratch_bytes);
Status fully_connected_s8_with(KernelPath path, const FcS8Dims& d, const S8Params& p, const PerChannel& q,
                               const int8_t* input, const int8_t* weights, const int32_t* bias, int8_t* output,
                               void* scratch, size_t scratch_bytes);

// acc[o] = bias[o] + sum_i (in[i] - in_zp) * w[o][i]: the exact int32 accumulators (no
// requantisation; p.output_zero_point and the clamp are ignored).
Status fully_connected_s8_s32(const FcS8Dims& d, int32_t input_zero_point, const int8_t* input, const int8_t* weights,
                              const int32_t* bias, int32_t* acc, void* scratch, size_t scratch_bytes);
Status fully_connected_s8_s32_with(KernelPath path, const FcS8Dims& d, int32_t input_zero_point, const int8_t* input,
                                   const int8_t* weights, const int32_t* bias, int32_t* acc, void* scratch,
                                   size_t scratch_bytes);

}  // namespace quant
}  // namespace sf

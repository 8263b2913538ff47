// Argument checks, path dispatch and the portable path of the int8 kernels (kernels.h).
#include "slowfeat/quant/kernels.h"

#include "kernels_impl.h"

namespace sf {
namespace quant {

namespace {

bool int8_range(int32_t v) { return v >= kInt8Min && v <= kInt8Max; }

Status check_params(const S8Params& p) {
  if (!int8_range(p.input_zero_point) || !int8_range(p.output_zero_point))
    return Status(StatusCode::kInvalidArgument, "int8 kernel: zero point outside [-128, 127]");
  if (!int8_range(p.act_min) || !int8_range(p.act_max) || p.act_min > p.act_max)
    return Status(StatusCode::kInvalidArgument, "int8 kernel: clamp range outside int8 or empty");
  return Status::ok();
}

Status check_bias(const int32_t* bias, uint32_t channels) {
  for (uint32_t c = 0; c < channels; ++c)
    if (bias[c] > kMaxBiasMagnitude || bias[c] < -kMaxBiasMagnitude)
      return Status(StatusCode::kInvalidArgument, "int8 kernel: |bias| above 2^24 (the accumulator bound)");
  return Status::ok();
}

Status check_per_channel(const PerChannel& q, uint32_t channels) {
  if (!q.multiplier || !q.shift) return Status(StatusCode::kInvalidArgument, "int8 kernel: null multiplier or shift");
  for (uint32_t c = 0; c < channels; ++c) {
    if (q.multiplier[c] < 0) return Status(StatusCode::kInvalidArgument, "int8 kernel: negative multiplier");
    if (q.shift[c] < -31 || q.shift[c] > 30)
      return Status(StatusCode::kInvalidArgument, "int8 kernel: shift outside [-31, 30]");
  }
  return Status::ok();
}

Status check_path(KernelPath path) {
  if (!kernel_path_available(path)) return Status(StatusCode::kInvalidArgument, "int8 kernel: path not compiled in");
  return Status::ok();
}

Status check_conv(KernelPath path, const ConvS8Dims& d, const int8_t* input, const int8_t* weights,
                  const int32_t* bias, const int8_t* output, const void* scratch, size_t scratch_bytes) {
  SF_RETURN_IF_ERROR(check_path(path));
  if (!input || !weights || !bias || !output)
    return Status(StatusCode::kInvalidArgument, "conv2d_s8: null input, weights, bias or output");
  if (d.in_h == 0 || d.in_w == 0 || d.in_c == 0 || d.out_c == 0 || d.kernel == 0 || d.stride == 0)
    return Status(StatusCode::kInvalidArgument, "conv2d_s8: zero dimension");
  if (d.pad >= d.kernel || d.in_h + 2 * d.pad < d.kernel || d.in_w + 2 * d.pad < d.kernel)
    return Status(StatusCode::kInvalidArgument, "conv2d_s8: kernel larger than the padded input");
  // k <= 65,536 keeps |acc| <= 65536 * 255 * 127 + |bias| inside int32 (model.h bounds the bias).
  if (d.in_c > 4096 || d.out_c > 4096 || d.kernel > 16 || d.in_h > 4096 || d.in_w > 4096 || d.k() > kMaxAccTerms)
    return Status(StatusCode::kInvalidArgument, "conv2d_s8: dimension beyond the supported range");
  const size_t need = conv2d_s8_scratch_bytes_for(path, d);
  if (need && (!scratch || scratch_bytes < need)) return Status(StatusCode::kOutOfMemory, "conv2d_s8: scratch too small");
  return Status::ok();
}

Status check_fc(KernelPath path, const FcS8Dims& d, const int8_t* input, const int8_t* weights, const int32_t* bias,
                const void* output, const void* scratch, size_t scratch_bytes) {
  SF_RETURN_IF_ERROR(check_path(path));
  if (!input || !weights || !bias || !output)
    return Status(StatusCode::kInvalidArgument, "fully_connected_s8: null input, weights, bias or output");
  if (d.in == 0 || d.out == 0) return Status(StatusCode::kInvalidArgument, "fully_connected_s8: zero dimension");
  if (d.in > kMaxAccTerms || d.out > 65536)
    return Status(StatusCode::kInvalidArgument, "fully_connected_s8: dimension beyond the supported range");
  const size_t need = fully_connected_s8_scratch_bytes_for(path, d);
  if (need && (!scratch || scratch_bytes < need))
    return Status(StatusCode::kOutOfMemory, "fully_connected_s8: scratch too small");
  return Status::ok();
}

}  // namespace

const char* kernel_path_name(KernelPath p) {
  switch (p) {
    case KernelPath::kPortable: return "portable";
    case KernelPath::kArmDsp: return "arm-dsp";
    case KernelPath::kAvx512Vnni: return "avx512-vnni";
    case KernelPath::kAvx2: return "avx2";
  }
  return "unknown";
}

bool kernel_path_available(KernelPath p) {
  switch (p) {
    case KernelPath::kPortable: return true;
    case KernelPath::kArmDsp:
#if defined(__ARM_FEATURE_DSP)
      return true;
#else
      return false;
#endif
    case KernelPath::kAvx512Vnni: return detail::avx512_vnni_compiled();
    case KernelPath::kAvx2: return detail::avx2_compiled();
  }
  return false;
}

KernelPath best_kernel_path() {
  if (kernel_path_available(KernelPath::kArmDsp)) return KernelPath::kArmDsp;
  if (kernel_path_available(KernelPath::kAvx512Vnni)) return KernelPath::kAvx512Vnni;
  if (kernel_path_available(KernelPath::kAvx2)) return KernelPath::kAvx2;
  return KernelPath::kPortable;
}

size_t conv2d_s8_scratch_bytes(const ConvS8Dims& d) { return conv2d_s8_scratch_bytes_for(best_kernel_path(), d); }
size_t fully_connected_s8_scratch_bytes(const FcS8Dims& d) {
  return fully_connected_s8_scratch_bytes_for(best_kernel_path(), d);
}

Status conv2d_s8_with(KernelPath path, const ConvS8Dims& d, const S8Params& p, const PerChannel& q,
                      const int8_t* input, const int8_t* weights, const int32_t* bias, int8_t* output, void* scratch,
                      size_t scratch_bytes, RowOrder order) {
  SF_RETURN_IF_ERROR(check_conv(path, d, input, weights, bias, output, scratch, scratch_bytes));
  SF_RETURN_IF_ERROR(check_params(p));
  SF_RETURN_IF_ERROR(check_per_channel(q, d.out_c));
  SF_RETURN_IF_ERROR(check_bias(bias, d.out_c));
  detail::run_conv2d_s8(path, d, p, q, input, weights, bias, output, scratch, order);
  return Status::ok();
}

Status conv2d_s8(const ConvS8Dims& d, const S8Params& p, const PerChannel& q, const int8_t* input,
                 const int8_t* weights, const int32_t* bias, int8_t* output, void* scratch, size_t scratch_bytes,
                 RowOrder order) {
  return conv2d_s8_with(best_kernel_path(), d, p, q, input, weights, bias, output, scratch, scratch_bytes, order);
}

void detail::run_conv2d_s8(KernelPath path, const ConvS8Dims& d, const S8Params& p, const PerChannel& q,
                           const int8_t* input, const int8_t* weights, const int32_t* bias, int8_t* output,
                           void* scratch, RowOrder order) {
  switch (path) {
#if defined(__ARM_FEATURE_DSP)
    case KernelPath::kArmDsp:
      conv2d_s8_arm_dsp(d, p, q, input, weights, bias, output, scratch, order);
      return;
#endif
    case KernelPath::kAvx512Vnni:
      conv2d_s8_avx512(d, p, q, input, weights, bias, output, scratch, order);
      return;
    case KernelPath::kAvx2:
      conv2d_s8_avx2(d, p, q, input, weights, bias, output, scratch, order);
      return;
    default:
      conv2d_s8_portable(d, p, q, input, weights, bias, output, scratch, order);
      return;
  }
}

void detail::run_fully_connected_s8(KernelPath path, const FcS8Dims& d, const S8Params& p, const PerChannel& q,
                                    const int8_t* input, const int8_t* weights, const int32_t* bias, int8_t* output,
                                    int32_t* acc_out, void* scratch) {
  switch (path) {
#if defined(__ARM_FEATURE_DSP)
    case KernelPath::kArmDsp:
      fully_connected_s8_arm_dsp(d, p, q, input, weights, bias, output, acc_out, scratch);
      return;
#endif
    case KernelPath::kAvx512Vnni:
      fully_connected_s8_avx512(d, p, q, input, weights, bias, output, acc_out, scratch);
      return;
    case KernelPath::kAvx2:
      fully_connected_s8_avx2(d, p, q, input, weights, bias, output, acc_out, scratch);
      return;
    default:
      fully_connected_s8_portable(d, p, q, input, weights, bias, output, acc_out, scratch);
      return;
  }
}

Status fully_connected_s8_with(KernelPath path, const FcS8Dims& d, const S8Params& p, const PerChannel& q,
                               const int8_t* input, const int8_t* weights, const int32_t* bias, int8_t* output,
                               void* scratch, size_t scratch_bytes) {
  SF_RETURN_IF_ERROR(check_fc(path, d, input, weights, bias, output, scratch, scratch_bytes));
  SF_RETURN_IF_ERROR(check_params(p));
  SF_RETURN_IF_ERROR(check_per_channel(q, d.out));
  SF_RETURN_IF_ERROR(check_bias(bias, d.out));
  detail::run_fully_connected_s8(path, d, p, q, input, weights, bias, output, nullptr, scratch);
  return Status::ok();
}

Status fully_connected_s8(const FcS8Dims& d, const S8Params& p, const PerChannel& q, const int8_t* input,
                          const int8_t* weights, const int32_t* bias, int8_t* output, void* scratch,
                          size_t scratch_bytes) {
  return fully_connected_s8_with(best_kernel_path(), d, p, q, input, weights, bias, output, scratch, scratch_bytes);
}

Status fully_connected_s8_s32_with(KernelPath path, const FcS8Dims& d, int32_t input_zero_point, const int8_t* input,
                                   const int8_t* weights, const int32_t* bias, int32_t* acc, void* scratch,
                                   size_t scratch_bytes) {
  SF_RETURN_IF_ERROR(check_fc(path, d, input, weights, bias, acc, scratch, scratch_bytes));
  S8Params p;
  p.input_zero_point = input_zero_point;
  SF_RETURN_IF_ERROR(check_params(p));
  SF_RETURN_IF_ERROR(check_bias(bias, d.out));
  detail::run_fully_connected_s8(path, d, p, PerChannel{}, input, weights, bias, nullptr, acc, scratch);
  return Status::ok();
}

Status fully_connected_s8_s32(const FcS8Dims& d, int32_t input_zero_point, const int8_t* input, const int8_t* weights,
                              const int32_t* bias, int32_t* acc, void* scratch, size_t scratch_bytes) {
  return fully_connected_s8_s32_with(best_kernel_path(), d, input_zero_point, input, weights, bias, acc, scratch,
                                     scratch_bytes);
}

// --- the portable path ---

namespace detail {

void conv2d_s8_portable(const ConvS8Dims& d, const S8Params& p, const PerChannel& q, const int8_t* input,
                        const int8_t* weights, const int32_t* bias, int8_t* output, void* scratch, RowOrder order) {
  const uint32_t oh = d.out_h(), ow = d.out_w(), kp = d.k_padded(), oc = d.out_c, ic = d.in_c;
  int16_t* col = static_cast<int16_t*>(scratch);
  int32_t* acc = reinterpret_cast<int32_t*>(static_cast<uint8_t*>(scratch) + static_cast<size_t>(kp) * sizeof(int16_t));
  const int32_t zp = p.input_zero_point;
  for (uint32_t i = 0; i < oh; ++i) {
    const uint32_t oy = row_at(order, oh, i);
    for (uint32_t ox = 0; ox < ow; ++ox) {
      // One im2col column, input zero point subtracted (padding = real 0 = 0).
      int16_t* c = col;
      for (uint32_t kh = 0; kh < d.kernel; ++kh) {
        const int32_t iy = static_cast<int32_t>(oy * d.stride + kh) - static_cast<int32_t>(d.pad);
        for (uint32_t kw = 0; kw < d.kernel; ++kw) {
          const int32_t ix = static_cast<int32_t>(ox * d.stride + kw) - static_cast<int32_t>(d.pad);
          if (iy < 0 || ix < 0 || iy >= static_cast<int32_t>(d.in_h) || ix >= static_cast<int32_t>(d.in_w)) {
            for (uint32_t ci = 0; ci < ic; ++ci) c[ci] = 0;
          } else {
            const int8_t* src = input + (static_cast<size_t>(iy) * d.in_w + static_cast<uint32_t>(ix)) * ic;
            for (uint32_t ci = 0; ci < ic; ++ci) c[ci] = static_cast<int16_t>(src[ci] - zp);
          }
          c += ic;
        }
      }
      for (uint32_t k = d.k(); k < kp; ++k) col[k] = 0;
      for (uint32_t o = 0; o < oc; ++o) acc[o] = bias[o];
      const int8_t* w = weights;
      for (uint32_t g = 0; g < kp; g += 4, w += static_cast<size_t>(oc) * 4) {
        const int32_t x0 = col[g], x1 = col[g + 1], x2 = col[g + 2], x3 = col[g + 3];
        for (uint32_t o = 0; o < oc; ++o)
          acc[o] += x0 * w[4 * o] + x1 * w[4 * o + 1] + x2 * w[4 * o + 2] + x3 * w[4 * o + 3];
      }
      int8_t* out = output + (static_cast<size_t>(oy) * ow + ox) * oc;
      for (uint32_t o = 0; o < oc; ++o) out[o] = requantize_output(acc[o], q.multiplier[o], q.shift[o], p);
    }
  }
}

void fully_connected_s8_portable(const FcS8Dims& d, const S8Params& p, const PerChannel& q, const int8_t* input,
                                 const int8_t* weights, const int32_t* bias, int8_t* output, int32_t* acc_out,
                                 void* scratch) {
  const uint32_t n_out = d.out, kp = d.in_padded();
  int32_t* acc = acc_out ? acc_out : static_cast<int32_t*>(scratch);
  const int32_t zp = p.input_zero_point;
  for (uint32_t o = 0; o < n_out; ++o) acc[o] = bias[o];
  const int8_t* w = weights;
  for (uint32_t g = 0; g < kp; g += 4, w += static_cast<size_t>(n_out) * 4) {
    int32_t x[4];
    for (uint32_t j = 0; j < 4; ++j) x[j] = g + j < d.in ? input[g + j] - zp : 0;  // never read past `in`
    for (uint32_t o = 0; o < n_out; ++o)
      acc[o] += x[0] * w[4 * o] + x[1] * w[4 * o + 1] + x[2] * w[4 * o + 2] + x[3] * w[4 * o + 3];
  }
  if (acc_out) return;
  for (uint32_t o = 0; o < n_out; ++o) output[o] = requantize_output(acc[o], q.multiplier[o], q.shift[o], p);
}

}  // namespace detail

}  // namespace quant
}  // namespace sf

// The O(1) argument checks the layer and GEMM kernels share, so that the float32 kernels
// (layers.cpp, gemm.cpp) and their bf16 twins (layers_bf16.cpp, gemm_bf16.cpp, bf16.cpp)
// refuse the same things (layers.h and gemm.h, "Argument checks").
#pragma once

#include <cstddef>

#include "slowfeat/nn/layers.h"

namespace sf {
namespace nn {
namespace detail {

// Conv dimensions the kernels can work with: stride and kernel > 0 (out_h() divides by the
// stride) and a kernel no larger than the padded input (else out_h() wraps around).
inline bool conv_dims_ok(const Conv2dDims& d) {
  return d.batch > 0 && d.in_c > 0 && d.out_c > 0 && d.stride > 0 && d.kernel > 0 && d.kernel <= d.in_h + 2 * d.pad &&
         d.kernel <= d.in_w + 2 * d.pad;
}

// Row strides of x / dx and y / dy at least the row lengths.
inline bool linear_strides_ok(const LinearDims& d) { return d.x_stride() >= d.in && d.y_stride() >= d.out; }

// A matrix stored as `lines` lines (rows of a row-major, columns of a column-major matrix)
// of `len` elements, `ld` elements apart: present, and its lines do not overlap (one line
// needs no stride).
inline bool lines_ok(const void* p, size_t lines, size_t ld, size_t len) {
  return p != nullptr && (lines <= 1 || ld >= len);
}

}  // namespace detail
}  // namespace nn
}  // namespace sf

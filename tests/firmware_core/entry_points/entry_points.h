// Bad arguments for every public firmware_core entry point (issue 11, controller side), one
// source per module of firmware_core/src (core.cpp, features.cpp, nn.cpp, nn_bf16.cpp,
// quant.cpp, rl.cpp) and the tests that run them (runner.cpp). Each row of a module's kCases
// calls one entry point with wrong shapes, null buffers, spans or arenas that are too small,
// out-of-range scales or NaN configs, or on an object that was never initialised, and expects
// the documented Status and outputs left untouched (the sentinel values below). Runs in the
// host and host-asan presets: ASan/UBSan turn any out-of-bounds access a refusal misses into
// a failure.
//
// MAINTAINERS: a new public function needs a row in its module's kCases (or, if it cannot
// fail, a row in kCannotFail with the reason). The test firmware_core.entry_points_listed
// (tools/check_entry_point_cases.sh, given this folder) lists every function
// libfirmware_core.a defines in the sf namespace (nm) and fails when one of them is named, in
// double quotes, in no source of this folder, so a function without a case is noticed in CI.
// Header-only functions (inline, templates) do not show up in nm: give them a row by hand
// (fit_pca_fixed, ... in features.cpp). There is no exemption table: every source is checked.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "slowfeat/core/span.h"
#include "slowfeat/core/status.h"
#include "slowfeat/nn/cnn_shape.h"

namespace sf_entry_points {

using sf::Status;
using sf::StatusCode;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();
// Outputs are pre-filled with these; a refusal must leave them as they are.
constexpr float kSentinel = -12345.0f;
constexpr uint8_t kSentinelByte = 0xA5;

#define EXPECT_STATUS(expr, expected_code)                                           \
  do {                                                                               \
    const ::sf::Status sf_s_ = (expr);                                               \
    EXPECT_EQ(sf_s_.code(), (expected_code)) << #expr << ": " << sf_s_.message();   \
    EXPECT_NE(std::strlen(sf_s_.message()), 0u) << #expr << ": a refusal must say why"; \
  } while (0)

inline bool all_equal(const float* p, size_t n, float v) {
  for (size_t i = 0; i < n; ++i)
    if (!(p[i] == v)) return false;
  return true;
}
inline bool all_equal(const uint8_t* p, size_t n, uint8_t v) {
  for (size_t i = 0; i < n; ++i)
    if (p[i] != v) return false;
  return true;
}

// A tiny network: 3 x 8 x 8 input, 2/2/2 channels, 4 hidden units, 2 extra features, 3 actions
// (the nn, nn_bf16 and rl cases share it).
constexpr sf::nn::CnnShape kTiny{3, 8, 2, 2, 2, 4, 2, 3};

// A valid two-record blob (kind "test") for the reader cases (core.cpp, rl.cpp).
std::vector<uint8_t> small_blob();

struct EntryPointCase {
  const char* entry_point;  // as nm -C names it, without the parameter list
  void (*run)();
};

// Defined functions that take no argument that can be wrong, or are private helpers of a
// class whose public entry points have cases. Each with the reason.
struct CannotFail {
  const char* entry_point;
  const char* reason;
};

// What a module hands the runner. `hardware_cases` run only where their condition holds
// (bf16: precision_supported(kBf16), i.e. a build with the bf16 kernels on a CPU with
// AVX512-BF16); elsewhere the runner reports them as skipped, with the reason.
struct ModuleTables {
  const char* module;
  sf::Span<const EntryPointCase> cases;
  sf::Span<const EntryPointCase> hardware_cases;
  sf::Span<const CannotFail> cannot_fail;
};

ModuleTables core_entry_points();
ModuleTables features_entry_points();
ModuleTables nn_entry_points();
ModuleTables nn_bf16_entry_points();
ModuleTables quant_entry_points();
ModuleTables rl_entry_points();

}  // namespace sf_entry_points

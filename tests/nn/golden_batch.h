// The golden batches of tests/data/cnn/<config>/ (tools/reference/make_cnn_reference.py):
// frames, taken actions, targets and features, and the loss of the taken actions' Q-values
// as the DQN computes it. Shared by the float32 golden test and the bf16 faithfulness test.
#pragma once

#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "nn_test_util.h"
#include "slowfeat/host/npy.h"
#include "slowfeat/nn/cnn_shape.h"
#include "slowfeat/nn/layers.h"

namespace sf {
namespace test {

constexpr uint64_t kGoldenWeightSeed = 1234;  // as WEIGHT_SEED in the script

inline std::vector<float> load_f32(const std::string& path, size_t expect) {
  const host::NpyArray a = host::read_npy(path);
  EXPECT_EQ(a.size(), expect) << path;
  const float* p = a.data<float>(path);
  return std::vector<float>(p, p + a.size());
}

struct GoldenBatch {
  GoldenBatch(const std::string& config, const nn::CnnShape& s)
      : dir(data_path("cnn/" + config)), frames(host::read_npy(dir + "/frames.npy")),
        actions(host::read_npy(dir + "/actions.npy")) {
    EXPECT_EQ(frames.shape.size(), 4u);
    n = static_cast<uint32_t>(frames.shape[0]);
    y = load_f32(dir + "/targets.npy", n);
    if (s.extra) extra = load_f32(dir + "/extra.npy", static_cast<size_t>(n) * s.extra);
    const uint8_t* base = frames.data<uint8_t>("frames");
    for (uint32_t i = 0; i < n; ++i) ptrs.push_back(base + static_cast<size_t>(i) * s.frame_bytes());
  }
  const int32_t* taken() const { return actions.data<int32_t>("actions"); }
  const float* features() const { return extra.empty() ? nullptr : extra.data(); }

  std::string dir;
  host::NpyArray frames, actions;
  uint32_t n = 0;
  std::vector<float> y, extra;
  std::vector<const uint8_t*> ptrs;
};

// Loss and dq of the taken actions, as the DQN computes them.
inline float loss_and_dq(const nn::CnnShape& s, uint32_t n, const float* q, const int32_t* actions, const float* y,
                         float* dq) {
  std::memset(dq, 0, sizeof(float) * n * s.actions);
  std::vector<float> pred(n), g(n);
  for (uint32_t i = 0; i < n; ++i) pred[i] = q[i * s.actions + static_cast<uint32_t>(actions[i])];
  const float loss = nn::huber_f32_forward(pred.data(), y, n, 1.0f);
  nn::huber_f32_backward(pred.data(), y, n, 1.0f, g.data());
  for (uint32_t i = 0; i < n; ++i) dq[i * s.actions + static_cast<uint32_t>(actions[i])] = g[i];
  return loss;
}

}  // namespace test
}  // namespace sf

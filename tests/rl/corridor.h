// A 1-D corridor rendered as 64x64 RGB frames: the test task of the DQN learner. Seven cells
// 9 pixels wide; the agent (green block) starts in cells 1..5, the goal (red block) is at one
// end, chosen per episode. Actions: 0 left, 1 right, 2..8 stay (the network has 9 outputs as
// in the paper). Reward -0.05 per step, +1 on reaching the goal (terminal); time limit 12
// steps (truncation). The goal side is visible only in the pixels, so a policy that ignores
// them cannot beat "walk to the nearer end, then the other" (mean return 0.81); the optimum
// walks straight to the goal, return 1 - 0.05 * (distance - 1) (mean 0.90).
#pragma once

#include <cstdint>
#include <cstring>

#include "slowfeat/core/rng.h"

namespace sf {
namespace test {

class Corridor {
 public:
  static constexpr int kCells = 7;
  static constexpr int kSize = 64;
  static constexpr int kFrameBytes = kSize * kSize * 3;
  static constexpr int kTimeLimit = 12;

  void reset(Pcg32& rng) { reset_to(1 + static_cast<int>(rng.below(5)), rng.below(2) == 0 ? 0 : kCells - 1); }
  void reset_to(int start, int goal) {
    pos_ = start;
    goal_ = goal;
    t_ = 0;
    render();
  }
  // Returns the reward; sets terminated / truncated.
  float step(uint32_t action, bool& terminated, bool& truncated) {
    if (action == 0 && pos_ > 0) --pos_;
    if (action == 1 && pos_ < kCells - 1) ++pos_;
    ++t_;
    terminated = pos_ == goal_;
    truncated = !terminated && t_ >= kTimeLimit;
    render();
    return terminated ? 1.0f : -0.05f;
  }
  const uint8_t* frame() const { return frame_; }
  float optimal_return() const {
    const int d = pos_ > goal_ ? pos_ - goal_ : goal_ - pos_;
    return 1.0f - 0.05f * static_cast<float>(d - 1);
  }

 private:
  void render() {
    std::memset(frame_, 0, sizeof(frame_));
    paint(goal_, 0);
    paint(pos_, 1);
  }
  void paint(int cell, int channel) {
    for (int y = 20; y < 44; ++y)
      for (int x = cell * 9; x < cell * 9 + 9; ++x) frame_[(y * kSize + x) * 3 + channel] = 255;
  }
  uint8_t frame_[kFrameBytes];
  int pos_ = 0, goal_ = 0, t_ = 0;
};

}  // namespace test
}  // namespace sf

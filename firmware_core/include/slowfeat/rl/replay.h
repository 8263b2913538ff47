// Replay ring buffer (Mnih et al. 2015) that stores each uint8 frame once: slot i holds the
// observation of one step and, once the step is taken, its action, reward and termination
// flag; the next state of slot i is slot i+1 when `has_next` says so (same episode). The
// last observation of an episode is a slot without a transition, so an episode of T steps
// costs T+1 frames instead of 2T. Optional per-slot external features (k floats) are stored
// the same way.
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/core/arena.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/core/status.h"

namespace sf {
namespace rl {

struct Transition {
  const uint8_t* frame;
  const uint8_t* next_frame;
  const float* extra;       // nullptr when k = 0
  const float* next_extra;
  uint32_t action;
  float reward;
  bool terminated;          // reached a terminal state: no bootstrap
};

class ReplayBuffer {
 public:
  // Slots = capacity + 1, so that `capacity` transitions fit even with an episode boundary.
  static constexpr size_t slots_for(uint32_t capacity) { return static_cast<size_t>(capacity) + 1; }
  static constexpr size_t arena_bytes(uint32_t capacity, size_t frame_bytes, uint32_t extra) {
    const size_t s = slots_for(capacity);
    return Arena::worst_case_bytes(s * frame_bytes) + Arena::worst_case_bytes(s * sizeof(float) * extra) +
           Arena::worst_case_bytes(s * sizeof(float)) + Arena::worst_case_bytes(s * sizeof(uint32_t)) +
           Arena::worst_case_bytes(s);
  }

  Status init(uint32_t capacity, size_t frame_bytes, uint32_t extra, Arena& arena);

  // First observation of an episode (ends any open episode without a transition).
  void begin_episode(const uint8_t* frame, const float* extra);
  // The step from the latest observation: action, reward, whether it terminated, and the
  // observation it led to (also the start of the next step unless the episode ended).
  void add_step(uint32_t action, float reward, bool terminated, const uint8_t* next_frame, const float* next_extra);

  // Number of stored transitions (slots with a valid next state).
  uint32_t size() const { return transitions_; }
  size_t slots() const { return slots_; }
  // Uniform sample of a slot index with a transition (caller: size() > 0).
  uint32_t sample_index(Pcg32& rng) const;
  Transition get(uint32_t slot) const;
  // n-step return from a slot with a transition: R = r_0 + gamma r_1 + ... over at most n
  // transitions of the same episode (fewer at termination, at a truncation, or at the newest
  // stored step), the bootstrap factor gamma^m (0 when the episode terminated inside the
  // window) and the slot whose next state the target bootstraps from.
  struct NStep {
    float ret;
    float discount;
    uint32_t last;
  };
  NStep n_step_return(uint32_t slot, uint32_t n, float gamma) const;

  // Raw storage, for checkpoints.
  uint8_t* frames() { return frames_; }
  float* extras() { return extras_; }
  float* rewards() { return rewards_; }
  uint32_t* actions() { return actions_; }
  uint8_t* flags() { return flags_; }
  const uint8_t* frames() const { return frames_; }
  const float* extras() const { return extras_; }
  const float* rewards() const { return rewards_; }
  const uint32_t* actions() const { return actions_; }
  const uint8_t* flags() const { return flags_; }
  size_t frame_bytes() const { return frame_bytes_; }
  uint32_t extra() const { return extra_; }
  // Cursor state: head (next slot to write), filled slots, transitions.
  void cursor(uint64_t out[3]) const;
  Status set_cursor(const uint64_t in[3]);

  static constexpr uint8_t kHasNext = 1, kTerminated = 2;

 private:
  uint32_t write_slot(const uint8_t* frame, const float* extra);

  uint8_t* frames_ = nullptr;
  float* extras_ = nullptr;
  float* rewards_ = nullptr;
  uint32_t* actions_ = nullptr;
  uint8_t* flags_ = nullptr;
  size_t frame_bytes_ = 0;
  uint32_t extra_ = 0;
  size_t slots_ = 0;
  uint32_t head_ = 0;       // next slot to write
  uint32_t filled_ = 0;     // slots written so far (<= slots_)
  uint32_t transitions_ = 0;
  bool open_ = false;       // an episode is running: slot head_-1 is its latest observation
};

// Linear epsilon schedule: start -> end over `decay_steps` steps, then end.
struct EpsilonSchedule {
  float start = 1.0f;
  float end = 0.05f;
  uint64_t decay_steps = 1;
  float at(uint64_t step) const {
    if (step >= decay_steps) return end;
    return start + (end - start) * (static_cast<float>(step) / static_cast<float>(decay_steps));
  }
};

}  // namespace rl
}  // namespace sf

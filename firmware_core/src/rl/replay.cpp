#include "slowfeat/rl/replay.h"

#include <cstring>

namespace sf {
namespace rl {

Status ReplayBuffer::init(uint32_t capacity, size_t frame_bytes, uint32_t extra, Arena& arena) {
  if (capacity < 1 || frame_bytes == 0) return Status(StatusCode::kInvalidArgument, "replay: zero capacity or frame size");
  slots_ = slots_for(capacity);
  frame_bytes_ = frame_bytes;
  extra_ = extra;
  frames_ = arena.allocate_array<uint8_t>(slots_ * frame_bytes).data();
  extras_ = extra ? arena.allocate_array<float>(slots_ * extra).data() : nullptr;
  rewards_ = arena.allocate_array<float>(slots_).data();
  actions_ = arena.allocate_array<uint32_t>(slots_).data();
  flags_ = arena.allocate_array<uint8_t>(slots_).data();
  if (!frames_ || (extra && !extras_) || !rewards_ || !actions_ || !flags_)
    return Status(StatusCode::kOutOfMemory, "replay: arena too small");
  std::memset(flags_, 0, slots_);
  head_ = filled_ = transitions_ = 0;
  open_ = false;
  return Status::ok();
}

uint32_t ReplayBuffer::write_slot(const uint8_t* frame, const float* extra) {
  const uint32_t s = head_;
  // Overwriting the oldest slot drops its transition, if it had one.
  if (flags_[s] & kHasNext) --transitions_;
  flags_[s] = 0;
  std::memcpy(frames_ + static_cast<size_t>(s) * frame_bytes_, frame, frame_bytes_);
  if (extra_) std::memcpy(extras_ + static_cast<size_t>(s) * extra_, extra, sizeof(float) * extra_);
  head_ = static_cast<uint32_t>((s + 1) % slots_);
  if (filled_ < slots_) ++filled_;
  return s;
}

void ReplayBuffer::begin_episode(const uint8_t* frame, const float* extra) {
  write_slot(frame, extra);
  open_ = true;
}

void ReplayBuffer::add_step(uint32_t action, float reward, bool terminated, const uint8_t* next_frame,
                            const float* next_extra) {
  if (!open_) {  // no observation to attach the step to: start an episode at next_frame
    begin_episode(next_frame, next_extra);
    return;
  }
  const uint32_t prev = static_cast<uint32_t>((head_ + slots_ - 1) % slots_);
  write_slot(next_frame, next_extra);
  actions_[prev] = action;
  rewards_[prev] = reward;
  flags_[prev] = static_cast<uint8_t>(kHasNext | (terminated ? kTerminated : 0));
  ++transitions_;
}

uint32_t ReplayBuffer::sample_index(Pcg32& rng) const {
  // Rejection sampling over filled slots: uniform over transitions, deterministic given rng.
  // Few slots lack a transition (one per episode plus the newest), so this loop is short.
  for (;;) {
    const uint32_t s = rng.below(filled_);
    if (flags_[s] & kHasNext) return s;
  }
}

Transition ReplayBuffer::get(uint32_t s) const {
  const uint32_t n = static_cast<uint32_t>((s + 1) % slots_);
  Transition t;
  t.frame = frames_ + static_cast<size_t>(s) * frame_bytes_;
  t.next_frame = frames_ + static_cast<size_t>(n) * frame_bytes_;
  t.extra = extra_ ? extras_ + static_cast<size_t>(s) * extra_ : nullptr;
  t.next_extra = extra_ ? extras_ + static_cast<size_t>(n) * extra_ : nullptr;
  t.action = actions_[s];
  t.reward = rewards_[s];
  t.terminated = (flags_[s] & kTerminated) != 0;
  return t;
}

ReplayBuffer::NStep ReplayBuffer::n_step_return(uint32_t slot, uint32_t n, float gamma) const {
  // Each slot's successor is written after it and overwritten after it, so following the
  // links from a slot with a transition never reaches stale data.
  NStep r{rewards_[slot], gamma, slot};
  for (uint32_t m = 1; m < n && !(flags_[r.last] & kTerminated); ++m) {
    const uint32_t next = static_cast<uint32_t>((r.last + 1) % slots_);
    if (!(flags_[next] & kHasNext)) break;
    r.ret += r.discount * rewards_[next];
    r.discount *= gamma;
    r.last = next;
  }
  if (flags_[r.last] & kTerminated) r.discount = 0.0f;
  return r;
}

void ReplayBuffer::cursor(uint64_t out[3]) const {
  out[0] = head_ | (open_ ? (1ull << 32) : 0ull);
  out[1] = filled_;
  out[2] = transitions_;
}

Status ReplayBuffer::set_cursor(const uint64_t in[3]) {
  const uint64_t head = in[0] & 0xffffffffull;
  if (head >= slots_ || in[1] > slots_ || in[2] > in[1]) return Status(StatusCode::kCorrupt, "replay: cursor out of range");
  head_ = static_cast<uint32_t>(head);
  open_ = (in[0] >> 32) != 0;
  filled_ = static_cast<uint32_t>(in[1]);
  transitions_ = static_cast<uint32_t>(in[2]);
  return Status::ok();
}

}  // namespace rl
}  // namespace sf

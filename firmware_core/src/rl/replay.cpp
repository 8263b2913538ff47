#include "slowfeat/rl/replay.h"

#include <cstring>

namespace sf {
namespace rl {

Status ReplayBuffer::init(uint32_t capacity, size_t frame_bytes, uint32_t extra, Arena& arena) {
  if (capacity < 1 || frame_bytes == 0) return Status(StatusCode::kInvalidArgument, "replay: zero capacity or frame size");
  // slots x frame_bytes (and slots itself, capacity + 1) in size_t: 32 bits on the controller.
  const uint64_t slots64 = static_cast<uint64_t>(capacity) + 1u;
  const uint64_t size_max = static_cast<size_t>(-1);
  if (slots64 > 0xFFFFFFFFu || slots64 > size_max / frame_bytes || slots64 * (extra ? extra : 1u) > size_max / sizeof(float))
    return Status(StatusCode::kInvalidArgument, "replay: capacity x frame size does not fit the address space");
  const size_t slots = slots_for(capacity);
  uint8_t* frames = arena.allocate_array<uint8_t>(slots * frame_bytes).data();
  float* extras = extra ? arena.allocate_array<float>(slots * extra).data() : nullptr;
  float* rewards = arena.allocate_array<float>(slots).data();
  uint32_t* actions = arena.allocate_array<uint32_t>(slots).data();
  uint8_t* flags = arena.allocate_array<uint8_t>(slots).data();
  if (!frames || (extra && !extras) || !rewards || !actions || !flags)
    return Status(StatusCode::kOutOfMemory, "replay: arena too small");
  slots_ = slots;
  frame_bytes_ = frame_bytes;
  extra_ = extra;
  frames_ = frames;
  extras_ = extras;
  rewards_ = rewards;
  actions_ = actions;
  flags_ = flags;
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
  if (frames_ == nullptr || frame == nullptr || (extra_ && extra == nullptr)) return;
  write_slot(frame, extra);
  open_ = true;
}

void ReplayBuffer::add_step(uint32_t action, float reward, bool terminated, const uint8_t* next_frame,
                            const float* next_extra) {
  if (frames_ == nullptr || next_frame == nullptr || (extra_ && next_extra == nullptr)) return;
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
  if (transitions_ == 0) return kNoSlot;
  for (;;) {
    const uint32_t s = rng.below(filled_);
    if (flags_[s] & kHasNext) return s;
  }
}

Transition ReplayBuffer::get(uint32_t s) const {
  if (s >= slots_) return Transition{nullptr, nullptr, nullptr, nullptr, 0, 0.0f, false};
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
  if (slot >= slots_) return NStep{0.0f, 0.0f, slot};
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
  if (out == nullptr) return;
  out[0] = head_ | (open_ ? (1ull << 32) : 0ull);
  out[1] = filled_;
  out[2] = transitions_;
}

Status ReplayBuffer::set_cursor(const uint64_t in[3]) {
  if (in == nullptr) return Status(StatusCode::kInvalidArgument, "replay: null cursor");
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

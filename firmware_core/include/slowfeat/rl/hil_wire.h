// The byte stream between the host (the twin) and the board in a hardware-in-the-loop run
// (`slowfeat hil`, targets/mps2_an500/hil_main.cpp): fixed little-endian messages, defined once
// here for both ends. Every message starts with a one-byte tag.
//
//   host -> board  'C' config: the learner's settings and its three generators (kConfigBytes)
//                  'B' begin episode: frame (frame bytes)
//                  'S' step: reward f32, terminated u8, episode_end u8, frame
//                  'Q' quit: the board answers with its policy and exits
//   board -> host  'R' ready: model id u32 (the export's kBlobId), D u32, learner arena bytes used u32,
//                  learner arena bytes u32
//                  'A' action u8, trained u8 (after 'B' and 'S')
//                  'P' policy: u32 byte count, then the controller-head blob (after 'Q')
//                  'E' error: u32 length, text (the board then exits with status 1)
//
// The config carries everything SlowFeatureLearnerConfig needs besides the backbone (whose
// hidden size and quantisation the board takes from its own flash); the board refuses one
// that does not fit its learner arena.
#pragma once

#include <cstddef>
#include <cstdint>

#include "slowfeat/core/rng.h"
#include "slowfeat/core/status.h"
#include "slowfeat/rl/slow_feature_learner.h"

namespace sf {
namespace rl {

constexpr uint8_t kHilConfig = 'C', kHilBegin = 'B', kHilStep = 'S', kHilQuit = 'Q';
constexpr uint8_t kHilReady = 'R', kHilAction = 'A', kHilPolicy = 'P', kHilError = 'E';
constexpr uint32_t kHilMagic = 0x32484653u;  // "SFH2": the first field of a config (the version)

// 1 tag + magic + 31 u32/f32 fields (every setting of SlowFeatureLearnerConfig but the
// backbone's) + 3 generator states (2 u64 + f32 + u32 each).
constexpr size_t kHilConfigFields = 31;
constexpr size_t kHilConfigBytes = 1 + 4 + kHilConfigFields * 4 + 3 * 24;
constexpr size_t kHilStepHeaderBytes = 1 + 4 + 1 + 1;  // tag, reward, terminated, episode_end

// Writes the 'C' message (kHilConfigBytes) into out. The config's state_dim and state_quant
// are not sent (the board's backbone decides them).
void encode_hil_config(const SlowFeatureLearnerConfig& c, const Pcg32State gens[3], uint8_t* out);
// Reads a 'C' message: kInvalidArgument for a null pointer, kCorrupt for another tag or magic.
// The values are checked by SlowFeatureLearner::init.
Status decode_hil_config(const uint8_t* in, size_t bytes, SlowFeatureLearnerConfig* c, Pcg32State gens[3]);

// Little-endian helpers shared by both ends.
inline void put_u32(uint8_t* p, uint32_t v) {
  p[0] = static_cast<uint8_t>(v);
  p[1] = static_cast<uint8_t>(v >> 8);
  p[2] = static_cast<uint8_t>(v >> 16);
  p[3] = static_cast<uint8_t>(v >> 24);
}
inline uint32_t get_u32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 | static_cast<uint32_t>(p[2]) << 16 |
         static_cast<uint32_t>(p[3]) << 24;
}

}  // namespace rl
}  // namespace sf

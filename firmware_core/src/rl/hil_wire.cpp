#include "slowfeat/rl/hil_wire.h"

#include <cstring>

namespace sf {
namespace rl {
namespace {

uint32_t bits_of(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}
float float_of(uint32_t u) {
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}
void put_u64(uint8_t* p, uint64_t v) {
  put_u32(p, static_cast<uint32_t>(v));
  put_u32(p + 4, static_cast<uint32_t>(v >> 32));
}
uint64_t get_u64(const uint8_t* p) { return static_cast<uint64_t>(get_u32(p)) | static_cast<uint64_t>(get_u32(p + 4)) << 32; }

}  // namespace

void encode_hil_config(const SlowFeatureLearnerConfig& c, const Pcg32State gens[3], uint8_t* out) {
  if (!out || !gens) return;
  const features::IncSfaParams& p = c.incsfa;
  const FeatureDqnConfig& h = c.head;
  const uint32_t fields[kHilConfigFields] = {
      p.whitening_dim,        p.output_dim,           bits_of(p.rank_threshold), h.features,
      h.hidden,               h.actions,              h.batch,                   bits_of(h.gamma),
      bits_of(h.adam.lr),     bits_of(h.adam.beta1),  bits_of(h.adam.beta2),     bits_of(h.adam.eps),
      bits_of(h.huber_delta), bits_of(h.grad_clip_norm), h.target_update_every,  c.replay_capacity,
      c.train_every,          c.learning_starts,      c.snapshot_every,          bits_of(c.epsilon.start),
      bits_of(c.epsilon.end), static_cast<uint32_t>(c.epsilon.decay_steps),
      bits_of(p.amnesic_n1),  bits_of(p.amnesic_n2),  bits_of(p.amnesic_m),      bits_of(p.amnesic_c),
      bits_of(p.mca_eta),     bits_of(p.gamma),       bits_of(p.init_scale),     bits_of(p.delta_rate),
      bits_of(p.deflation_step)};
  out[0] = kHilConfig;
  put_u32(out + 1, kHilMagic);
  uint8_t* q = out + 5;
  for (uint32_t f : fields) put_u32(q, f), q += 4;
  for (int g = 0; g < 3; ++g) {
    put_u64(q, gens[g].state);
    put_u64(q + 8, gens[g].increment);
    put_u32(q + 16, bits_of(gens[g].spare_normal));
    put_u32(q + 20, gens[g].has_spare_normal);
    q += 24;
  }
}

Status decode_hil_config(const uint8_t* in, size_t bytes, SlowFeatureLearnerConfig* c, Pcg32State gens[3]) {
  if (!in || !c || !gens) return Status(StatusCode::kInvalidArgument, "hil config: null pointer");
  if (bytes < kHilConfigBytes || in[0] != kHilConfig || get_u32(in + 1) != kHilMagic)
    return Status(StatusCode::kCorrupt, "hil config: not a config message of this protocol version");
  uint32_t f[kHilConfigFields];
  const uint8_t* q = in + 5;
  for (uint32_t& v : f) v = get_u32(q), q += 4;
  SlowFeatureLearnerConfig r = *c;
  r.incsfa.whitening_dim = f[0];
  r.incsfa.output_dim = f[1];
  r.incsfa.rank_threshold = float_of(f[2]);
  r.head.features = f[3];
  r.head.hidden = f[4];
  r.head.actions = f[5];
  r.head.batch = f[6];
  r.head.gamma = float_of(f[7]);
  r.head.adam.lr = float_of(f[8]);
  r.head.adam.beta1 = float_of(f[9]);
  r.head.adam.beta2 = float_of(f[10]);
  r.head.adam.eps = float_of(f[11]);
  r.head.huber_delta = float_of(f[12]);
  r.head.grad_clip_norm = float_of(f[13]);
  r.head.target_update_every = f[14];
  r.replay_capacity = f[15];
  r.train_every = f[16];
  r.learning_starts = f[17];
  r.snapshot_every = f[18];
  r.epsilon.start = float_of(f[19]);
  r.epsilon.end = float_of(f[20]);
  r.epsilon.decay_steps = f[21];
  r.incsfa.amnesic_n1 = float_of(f[22]);
  r.incsfa.amnesic_n2 = float_of(f[23]);
  r.incsfa.amnesic_m = float_of(f[24]);
  r.incsfa.amnesic_c = float_of(f[25]);
  r.incsfa.mca_eta = float_of(f[26]);
  r.incsfa.gamma = float_of(f[27]);
  r.incsfa.init_scale = float_of(f[28]);
  r.incsfa.delta_rate = float_of(f[29]);
  r.incsfa.deflation_step = float_of(f[30]);
  for (int g = 0; g < 3; ++g) {
    gens[g].state = get_u64(q);
    gens[g].increment = get_u64(q + 8);
    gens[g].spare_normal = float_of(get_u32(q + 16));
    gens[g].has_spare_normal = get_u32(q + 20);
    q += 24;
  }
  *c = r;
  return Status::ok();
}

}  // namespace rl
}  // namespace sf

// Pcg32: the one pseudo-random generator of the project (O'Neill's PCG-XSH-RR 64/32).
// Every random draw in slowfeat comes from a Pcg32 that the caller seeds and passes in
// explicitly, so runs are reproducible bit for bit on host and controller. Its full state
// (including the cached second normal deviate) can be saved and restored to resume a run.
#pragma once

#include <cstdint>

namespace sf {

struct Pcg32State {
  uint64_t state = 0;
  uint64_t increment = 0;  // always odd: selects one of 2^63 streams
  float spare_normal = 0.0f;
  uint32_t has_spare_normal = 0;
};

class Pcg32 {
 public:
  // `stream` picks an independent sequence for the same seed (e.g. one per environment).
  explicit Pcg32(uint64_t seed = 0x853c49e6748fea9bULL, uint64_t stream = 0xda3e39cb94b95bdbULL);

  uint32_t next_u32();
  // Uniform integer in [0, bound), unbiased (Lemire's method). bound == 0 returns 0.
  uint32_t below(uint32_t bound);
  // Uniform float in [0, 1) with 24 random bits.
  float uniform();
  float uniform(float lo, float hi) { return lo + (hi - lo) * uniform(); }
  // Uniform double in [0, 1) with 53 random bits (two draws).
  double uniform_double();
  double uniform_double(double lo, double hi) { return lo + (hi - lo) * uniform_double(); }
  // Standard normal deviate (Marsaglia polar method; the second deviate is cached).
  float normal();
  float normal(float mean, float stddev) { return mean + stddev * normal(); }

  Pcg32State state() const;
  // Restores a state() result. An even increment (not a valid PCG stream) is made odd rather
  // than refused, so any state keeps the generator's full period.
  void set_state(const Pcg32State& s);

 private:
  uint64_t state_;
  uint64_t increment_;
  float spare_normal_ = 0.0f;
  bool has_spare_normal_ = false;
};

}  // namespace sf

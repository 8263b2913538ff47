#include "slowfeat/experiment/seeds.h"

namespace sf {
namespace experiment {
namespace {

uint64_t mix(uint64_t z) {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

}  // namespace

uint64_t derive_seed(uint64_t seed, Purpose purpose, uint64_t index) {
  return mix(mix(mix(seed) ^ static_cast<uint64_t>(purpose)) ^ index);
}

}  // namespace experiment
}  // namespace sf

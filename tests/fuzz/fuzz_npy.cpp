// libFuzzer target: the .npy reader (host_sim/io/npy.h), through which every array slowfeat
// reads comes in (features, frames, actions, lengths, network weights).
#include <cstdint>
#include <vector>

#include "fuzz_check.h"
#include "slowfeat/host/npy.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const char* const name = "fuzz-input.npy";
  const std::vector<uint8_t> file(data, data + size);
  sf::host::NpyArray a;
  if (!sf::fuzz::accepted([&] { a = sf::host::parse_npy(file, name); }, name)) return 0;
  // An accepted array holds exactly its shape's bytes, and converting it reads all of them.
  if (a.bytes.size() != a.size() * a.item_bytes()) sf::fuzz::fail("accepted array with another byte count than its shape");
  if (a.descr != "|b1") {
    const std::vector<double> v = a.to_double(name);
    if (v.size() != a.size()) sf::fuzz::fail("to_double() returned another element count");
  }
  return 0;
}

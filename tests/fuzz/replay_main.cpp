// main() for the fuzz targets in builds without libFuzzer (the host and host-asan presets):
// feeds every file of the directories or files given on the command line to
// LLVMFuzzerTestOneInput once, so the committed seed corpus and any reproducer added to it are
// replayed by every test run (under ASan/UBSan in host-asan), not only in the fuzz build.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "slowfeat/host/files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  std::vector<std::string> inputs;
  for (int i = 1; i < argc; ++i) {
    if (fs::is_directory(argv[i])) {
      for (const auto& e : fs::directory_iterator(argv[i]))
        if (e.is_regular_file()) inputs.push_back(e.path().string());
    } else {
      inputs.push_back(argv[i]);
    }
  }
  if (inputs.empty()) {
    std::fprintf(stderr, "%s: no inputs (give corpus directories or files)\n", argv[0]);
    return 2;
  }
  for (const std::string& p : inputs) {
    const std::vector<uint8_t> bytes = sf::host::read_file(p);
    LLVMFuzzerTestOneInput(bytes.data(), bytes.size());
  }
  std::printf("replayed %zu inputs\n", inputs.size());
  return 0;
}

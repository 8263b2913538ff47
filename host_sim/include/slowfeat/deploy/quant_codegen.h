// The C++ form of a quantised policy for firmware builds: a header declaring
// `extern const sf::quant::QuantPolicy <ns>::kPolicy` with the shapes as constexpr values
// (so that an image can static_assert its arena), and a source defining every array as a
// namespace-scope `const` object with constant initialisation, which the linker puts in .rodata
// (flash). int8 arrays are written as string literals (fast to compile at 2 MB).
#pragma once

#include <string>

#include "slowfeat/quant/model.h"

namespace sf {
namespace deploy {

struct CodegenOptions {
  std::string name = "policy_model";  // file names <name>.h / <name>.cpp
  std::string ns = "sf_model";        // C++ namespace of kPolicy
  std::string provenance;             // a line for the header comment
};

// Writes DIR/<name>.h and DIR/<name>.cpp (atomically, DIR created).
void write_policy_cpp(const std::string& dir, const quant::QuantPolicy& p, const CodegenOptions& o);

}  // namespace deploy
}  // namespace sf

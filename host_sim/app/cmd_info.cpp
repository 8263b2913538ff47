// `slowfeat info`: what this build is (version, compiler, build type, blob format, the float
// kernels' instruction set).
#include <cstdio>

#include "commands.h"
#include "slowfeat/core/blob.h"
#include "slowfeat/nn/precision.h"
#include "slowfeat_version.h"

namespace sf {
namespace app {

void add_info_command(CLI::App& app, ExitStatus&) {
  CLI::App* cmd = app.add_subcommand("info", "Print build information");
  cmd->callback([] {
    std::printf("slowfeat %s\n", SLOWFEAT_VERSION);
    std::printf("build type: %s\ncompiler: %s\n", SLOWFEAT_BUILD_TYPE, SLOWFEAT_COMPILER);
    std::printf("blob format version: %u\n", static_cast<unsigned>(kBlobVersion));
    std::printf("float kernels: %s\n", nn::float_kernels_isa());
  });
}

}  // namespace app
}  // namespace sf

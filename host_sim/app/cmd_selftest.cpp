// `slowfeat selftest`: the controller's self-test suites, run on this host.
#include <cstdio>

#include "check.h"
#include "commands.h"
#include "suites.h"

namespace sf {
namespace app {

void add_selftest_command(CLI::App& app, ExitStatus& exit) {
  CLI::App* cmd = app.add_subcommand("selftest", "Run the firmware_core self-test suites on the host");
  cmd->callback([&exit] {
    selftest::Checker checker([](const char* text) { std::fputs(text, stdout); });
    selftest::run_all_suites(checker);
    std::printf("selftest: %u checks, %u failures\n", checker.checks(), checker.failures());
    if (checker.failures() != 0) exit.code = 1;
  });
}

}  // namespace app
}  // namespace sf

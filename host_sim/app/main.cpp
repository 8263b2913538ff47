// slowfeat: the experiment program (twin, network, features, transfer experiments).
#include <csignal>
#include <cstdio>
#include <exception>

#include "commands.h"
#include "slowfeat_version.h"

int main(int argc, char** argv) {
  // Past a file-size limit (RLIMIT_FSIZE, e.g. a quota'd batch system) the kernel would kill
  // the process with SIGXFSZ mid-write; ignored, the write fails with EFBIG instead and the
  // program reports which file could not be written, like a full disk (ENOSPC).
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App app{"slowfeat: learn a skill, compress it into slow features, transfer them (host tools)"};
  app.set_version_flag("--version", std::string("slowfeat ") + SLOWFEAT_VERSION);
  app.require_subcommand(1);
  sf::app::ExitStatus exit;
  sf::app::add_info_command(app, exit);
  sf::app::add_selftest_command(app, exit);
  sf::app::add_render_command(app, exit);
  sf::app::add_rollout_command(app, exit);
  sf::app::add_features_command(app, exit);
  sf::app::add_net_command(app, exit);
  sf::app::add_train_command(app, exit);
  sf::app::add_evaluate_command(app, exit);
  sf::app::add_collect_command(app, exit);
  sf::app::add_run_command(app, exit);
  sf::app::add_plan_command(app, exit);
  sf::app::add_analyze_command(app, exit);
  sf::app::add_report_command(app, exit);
  sf::app::add_export_command(app, exit);
  sf::app::add_quant_command(app, exit);
  sf::app::add_hil_command(app, exit);
  if (argc > 1 && argv[1][0] != '-') {
    bool known = false;
    for (const CLI::App* c : app.get_subcommands([](const CLI::App*) { return true; })) known = known || c->get_name() == argv[1];
    if (!known) {
      std::fprintf(stderr, "slowfeat: error: unknown command '%s'\nRun with --help for the list of commands.\n", argv[1]);
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version arrive as "parse errors" with status 0: CLI11 prints them. Every
    // real usage error (a missing option, an extra argument, a value out of range) exits 2
    // with the program's prefix, like the usage errors the commands find themselves.
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
    std::fprintf(stderr, "slowfeat: error: %s\nRun with --help for more information.\n", e.what());
    return 2;
  } catch (const sf::app::UsageError& e) {
    std::fprintf(stderr, "slowfeat: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "slowfeat: error: %s\n", e.what());
    return 1;
  }
  return exit.code;
}

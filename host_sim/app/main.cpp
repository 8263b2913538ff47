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
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const sf::app::UsageError& e) {
    std::fprintf(stderr, "slowfeat: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "slowfeat: error: %s\n", e.what());
    return 1;
  }
  return exit.code;
}

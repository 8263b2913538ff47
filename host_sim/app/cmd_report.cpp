// `slowfeat report RUN_ROOT [RUN_ROOT...]`: the report (experiment/report.h), merging the
// transfer runs of several run roots (e.g. seeds run on different machines) into the first
// one, or into --out.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "slowfeat/experiment/report.h"

namespace sf {
namespace app {

void add_report_command(CLI::App& app, ExitStatus& exit) {
  auto roots = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("report", "Write report.md and the figures of one or more run roots");
  cmd->add_option("run_roots", *roots, "run roots (analyzed); their transfer runs are merged")->required();
  cmd->add_option("--out", *out, "directory for the merged report (default: the first run root)");
  cmd->callback([roots, out, &exit] {
    const experiment::ReportOutcome r = experiment::write_report(*roots, *out);
    for (const std::string& w : r.warnings) std::fprintf(stderr, "slowfeat: warning: %s\n", w.c_str());
    std::printf("report: %s (%zu figures)\n", r.report.c_str(), r.figures.size());
    // report.md is written (it says the figures are missing, and why), but a report without
    // its figures is not a success: scripts and `slowfeat run` must see it.
    if (!r.figures_error.empty()) {
      std::fprintf(stderr, "slowfeat: error: the figures were not drawn: %s\n", r.figures_error.c_str());
      exit.code = 1;
    }
  });
}

}  // namespace app
}  // namespace sf

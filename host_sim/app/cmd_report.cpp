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

void add_report_command(CLI::App& app, ExitStatus&) {
  auto roots = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("report", "Write report.md and the figures of one or more run roots");
  cmd->add_option("run_roots", *roots, "run roots (analyzed); their transfer runs are merged")->required();
  cmd->add_option("--out", *out, "directory for the merged report (default: the first run root)");
  cmd->callback([roots, out] {
    const experiment::ReportOutcome r = experiment::write_report(*roots, *out);
    for (const std::string& w : r.warnings) std::fprintf(stderr, "slowfeat: warning: %s\n", w.c_str());
    std::printf("report: %s (%zu figures)\n", r.report.c_str(), r.figures.size());
  });
}

}  // namespace app
}  // namespace sf

// `slowfeat analyze RUN_ROOT`: correlations, heatmaps, transfer results and resources of a
// run root (experiment/analysis.h) into RUN_ROOT/analysis/.
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "slowfeat/experiment/analysis.h"
#include "slowfeat/experiment/report.h"

namespace sf {
namespace app {

void add_analyze_command(CLI::App& app, ExitStatus&) {
  auto root = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("analyze", "Statistics, correlations and heatmaps of a run root");
  auto source = std::make_shared<std::string>();
  cmd->add_option("run_root", *root, "run root of slowfeat run / plan")->required();
  cmd->add_option("--source", *source, "the trained source of a root made with --source (default: its source_model)");
  cmd->callback([root, source] {
    host::ProgressLine progress(stderr);
    const nlohmann::json a = experiment::analyze_root(*root, &progress, *source);
    progress.finish();
    std::printf("analyze: %zu transfer runs", a["runs"].size());
    if (a.contains("correlations")) std::printf(", correlations of %zu representations", a["correlations"].size());
    if (a.contains("heatmaps")) std::printf(", heatmaps on a %s-cell grid", a["heatmaps"]["grid"].dump().c_str());
    std::printf(" -> %s/analysis/analysis.json\n", root->c_str());
  });
}

}  // namespace app
}  // namespace sf

// Report: the paper's results section from one or more run roots (seeds run on different
// machines merge): the transfer statistics (mean % path covered per mode and N, Welch's
// t-test between every pair of modes per N, over the pooled test results as the paper does
// and over seed means when there are several seeds), the figures (tools/plot/report_figures.py)
// and RUN_ROOT/report.md with our numbers beside the paper's.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sf {
namespace experiment {

// The statistics of merged runs (`runs` as in analysis.json).
nlohmann::json transfer_statistics(const nlohmann::json& runs, const std::vector<std::string>& modes,
                                   const std::vector<uint32_t>& configs);

// "per seed 38.8 / 30.9 / 19.5; " from one mode's cell of transfer_statistics (its
// path_seed_means, in seed order); "" for a cell of one seed. The main table's text.
std::string seed_means_text(const nlohmann::json& cell);

struct ReportOutcome {
  std::string report;                  // path of report.md
  std::vector<std::string> figures;    // PNG files written
  std::vector<std::string> warnings;
  std::string figures_error;           // why the figures could not be drawn ("" when they were)
};

// Reads ROOT/analysis/analysis.json of every root; writes into `out_root` (the first root if
// empty): analysis/statistics.json, analysis/fig_*.png and report.md.
ReportOutcome write_report(const std::vector<std::string>& roots, const std::string& out_root);

}  // namespace experiment
}  // namespace sf

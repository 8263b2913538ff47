// Analysis (SPEC section 6): everything the report needs, computed from a run root's files.
//  - transfer results: every target run's test results at its best checkpoint and its
//    learning curve, and the reference policies on the same sets;
//  - correlations (Pearson r) of every unit of the full hidden layer and of the PCA, SFA and
//    IncSFA features with every high-level feature over the activation dataset; the max |r|
//    per feature with its unit (1-based, as the paper counts), and sorted |r| curves;
//  - heatmaps: the mean response of the first units of each projection (and of the full-layer
//    neurons most correlated with D(tip, goal) and D(tip, obstacle)) to the tip position, the
//    relative goal position and the relative obstacle position, sweeping the twin over a grid
//    and averaging over goal / obstacle layouts;
//  - resources per mode: parameters, bytes and multiply-accumulates of the new network's last
//    layer and of the transfer map.
// Output: RUN_ROOT/analysis/analysis.json and analysis/heatmap_*.npy.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "slowfeat/experiment/profile.h"
#include "slowfeat/host/progress.h"

namespace sf {
namespace experiment {

// The high-level features of SPEC section 6, in the paper's table order.
extern const char* const kHighLevelFeatures[9];

// `source`: the source run or model directory (default: ROOT/source, or the profile's
// source_model resolved against the working directory).
nlohmann::json analyze_root(const std::string& root, host::ProgressLine* progress = nullptr, const std::string& source = "");

// Correlations of every column of `units` (rows x n_units, row-major) with each high-level
// feature of a collected dataset (joints rows x 6, the two distances, path_blocked).
nlohmann::json correlation_table(const std::vector<float>& units, size_t rows, size_t n_units,
                                 const std::vector<double>& joints, const std::vector<double>& d_goal,
                                 const std::vector<double>& d_obstacle, const std::vector<uint8_t>& blocked);

}  // namespace experiment
}  // namespace sf

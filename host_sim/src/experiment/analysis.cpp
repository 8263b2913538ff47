#include "slowfeat/experiment/analysis.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <type_traits>
#include <stdexcept>
#include <vector>

#include "slowfeat/core/fpu.h"
#include "slowfeat/experiment/episode_player.h"
#include "slowfeat/experiment/plan.h"
#include "slowfeat/experiment/protocol.h"
#include "slowfeat/experiment/run_dir.h"
#include "slowfeat/experiment/seeds.h"
#include "slowfeat/experiment/source_features.h"
#include "slowfeat/experiment/statistics.h"
#include "slowfeat/experiment/train_config.h"
#include "slowfeat/experiment/training_episodes.h"
#include "slowfeat/experiment/transfer.h"
#include "slowfeat/host/files.h"
#include "slowfeat/host/npy.h"
#include "slowfeat/sim/config_sampler.h"
#include "slowfeat/sim/episode_writer.h"
#include "slowfeat/sim/geometry.h"
#include "slowfeat/sim/rasterizer.h"
#include "slowfeat/sim/ur10_kinematics.h"

namespace fs = std::filesystem;

namespace sf {
namespace experiment {

const char* const kHighLevelFeatures[9] = {"joint 1", "joint 2", "joint 3", "joint 4", "joint 5",
                                           "joint 6", "D(tip, goal)", "D(tip, obstacle)", "path blocked"};

namespace {

template <typename T>
std::vector<T> npy_vector(const std::string& path, size_t expect_rows, size_t cols) {
  const host::NpyArray a = host::read_npy(path);
  size_t n = 1;
  for (size_t d : a.shape) n *= d;
  if (a.shape.empty() || a.shape[0] != expect_rows || n != expect_rows * cols)
    throw std::runtime_error(path + ": expected " + std::to_string(expect_rows) + " x " + std::to_string(cols) +
                             " values");
  if (std::is_same<T, uint8_t>::value && a.descr == "|b1") {  // bool arrays: one byte, 0 or 1
    const uint8_t* p = a.bytes.data();
    return std::vector<T>(p, p + n);
  }
  const T* p = a.data<T>(path);
  return std::vector<T>(p, p + n);
}

std::vector<double> series(const std::vector<ResultSummary>& rs, double (ResultSummary::*m)[3], int g) {
  std::vector<double> out;
  for (const ResultSummary& r : rs) out.push_back((r.*m)[g]);
  return out;
}

nlohmann::json results_json(const PolicyResults& p) {
  return {{"test_path", series(p.test, &ResultSummary::path_pct, 0)},
          {"test_path_blocked", series(p.test, &ResultSummary::path_pct, 1)},
          {"test_path_free", series(p.test, &ResultSummary::path_pct, 2)},
          {"test_success", series(p.test, &ResultSummary::success_pct, 0)},
          {"test_success_blocked", series(p.test, &ResultSummary::success_pct, 1)},
          {"test_success_free", series(p.test, &ResultSummary::success_pct, 2)},
          {"test_stuck", series(p.test, &ResultSummary::stuck_pct, 0)}};
}

PolicyResults cached_results(const std::string& path) { return policy_results_from_json(read_json_file(path).at("results")); }

// Transfer runs: RUN_ROOT/targets/*/ with a finished evaluation.
nlohmann::json transfer_runs(const std::string& root, nlohmann::json* reference) {
  nlohmann::json runs = nlohmann::json::array();
  std::vector<fs::path> dirs;
  std::error_code ec;
  if (fs::is_directory(root + "/targets", ec))
    for (const fs::directory_entry& e : fs::directory_iterator(root + "/targets")) dirs.push_back(e.path());
  std::sort(dirs.begin(), dirs.end());
  for (const fs::path& d : dirs) {
    RunDir dir(d.string());
    if (!dir.has_manifest() || !dir.exists("evaluation.json")) continue;
    const nlohmann::json m = dir.read_manifest(), ev = read_json_file(dir.file("evaluation.json"));
    const nlohmann::json& c = m["config"];
    nlohmann::json r = results_json(cached_results(dir.file(RunDir::evaluation_name(ev["best_episode"].get<uint32_t>()))));
    r["dir"] = "targets/" + d.filename().string();
    r["mode"] = c["transfer"]["mode"];
    r["N"] = c["configs"];
    r["seed"] = c["seed"];
    r["k"] = m.contains("transfer_inputs") ? m["transfer_inputs"]["k"] : nlohmann::json(0);
    r["best_episode"] = ev["best_episode"];
    r["curve"] = nlohmann::json::array();
    for (const nlohmann::json& cp : ev["checkpoints"])
      r["curve"].push_back({{"episode", cp["episode"]},
                            {"test_path_mean", cp["test"]["all"]["path_pct"]["mean"]},
                            {"test_path_std", cp["test"]["all"]["path_pct"]["std"]},
                            {"validation_path_mean", cp["validation"]["all"]["path_pct"]["mean"]}});
    if (reference->is_null())
      for (const char* name : {"random", "scripted"})
        (*reference)[name] = results_json(cached_results(dir.file(std::string("evaluation/reference-") + name + ".json")));
    runs.push_back(r);
  }
  return runs;
}

}  // namespace

nlohmann::json correlation_table(const std::vector<float>& units, size_t rows, size_t n, const std::vector<double>& joints,
                                 const std::vector<double>& d_goal, const std::vector<double>& d_obstacle,
                                 const std::vector<uint8_t>& blocked) {
  // Features as double columns.
  std::vector<std::vector<double>> f(9, std::vector<double>(rows));
  for (size_t t = 0; t < rows; ++t) {
    for (int j = 0; j < 6; ++j) f[static_cast<size_t>(j)][t] = joints[t * 6 + static_cast<size_t>(j)];
    f[6][t] = d_goal[t];
    f[7][t] = d_obstacle[t];
    f[8][t] = blocked[t] ? 1.0 : 0.0;
  }
  std::vector<double> u(rows);
  nlohmann::json table = nlohmann::json::array();
  std::vector<std::vector<double>> r(9, std::vector<double>(n));
  for (size_t k = 0; k < n; ++k) {
    for (size_t t = 0; t < rows; ++t) u[t] = units[t * n + k];
    for (size_t j = 0; j < 9; ++j) r[j][k] = pearson(u.data(), f[j].data(), rows);
  }
  for (size_t j = 0; j < 9; ++j) {
    nlohmann::json e = {{"feature", kHighLevelFeatures[j]}};
    const double sd = sample_std(f[j]);
    if (!(sd > 1e-12)) {
      e["undefined"] = std::string(kHighLevelFeatures[j]) +
                       " is constant over the dataset (" + std::to_string(f[j].empty() ? 0.0 : f[j][0]) +
                       "): its correlation with any unit is undefined" +
                       (j == 4 ? " (the twin keeps the tool pointing down, theta5 = -pi/2; the paper's simulator moved it)"
                               : "");
      table.push_back(e);
      continue;
    }
    double best = -1.0;
    size_t at = 0, defined = 0;
    std::vector<double> abs_sorted;
    for (size_t k = 0; k < n; ++k) {
      if (std::isnan(r[j][k])) continue;
      ++defined;
      abs_sorted.push_back(std::fabs(r[j][k]));
      if (std::fabs(r[j][k]) > best) best = std::fabs(r[j][k]), at = k;
    }
    std::sort(abs_sorted.begin(), abs_sorted.end(), std::greater<double>());
    e["max_abs_r"] = best;
    e["r"] = r[j][at];
    e["unit"] = at + 1;  // 1-based, as the paper counts units
    e["units_defined"] = defined;
    e["units_constant"] = n - defined;
    e["abs_sorted"] = abs_sorted;
    table.push_back(e);
  }
  return table;
}

namespace {

// The source dataset's decisions per cell of the tip map (row 0 = +y, as the maps): the tip of
// each row from its joint angles (forward kinematics of the twin's arm), checked against the
// row's recorded tip-goal distance, so that a kinematics that is not the twin's cannot pass.
// A heatmap cell the source seldom visits is a state outside the data its projections were
// fitted on (docs/experiment.md): the report marks those cells.
std::vector<int32_t> dataset_tip_visits(const std::vector<double>& joints, const std::vector<double>& goal,
                                        const std::vector<double>& d_tip_goal, uint32_t grid) {
  const size_t rows = d_tip_goal.size();
  std::vector<int32_t> visits(static_cast<size_t>(grid) * grid, 0);
  const double hx = sim::kTableHalfX, hy = sim::kTableHalfY;
  for (size_t t = 0; t < rows; ++t) {
    sim::JointAngles q;
    for (int j = 0; j < 6; ++j) q[static_cast<size_t>(j)] = joints[t * 6 + static_cast<size_t>(j)];
    const sim::Vec2 tip = sim::ur10_tip(q);
    const double d = sim::distance(tip, sim::Vec2{goal[t * 2], goal[t * 2 + 1]});
    if (std::fabs(d - d_tip_goal[t]) > 1e-6)
      throw std::runtime_error("collect/: row " + std::to_string(t) + ": the joints' tip is " + std::to_string(d) +
                               " m from the goal, the dataset records " + std::to_string(d_tip_goal[t]) + " m");
    const auto cell = [grid](double u) {
      return static_cast<size_t>(std::clamp(static_cast<long>(std::floor(u * grid)), 0L, static_cast<long>(grid) - 1));
    };
    ++visits[cell((hy - tip.y) / (2 * hy)) * grid + cell((tip.x + hx) / (2 * hx))];
  }
  return visits;
}

// The sweeps of SPEC section 6's heatmaps. Units: the first `first` SFA and PCA outputs and
// two full-layer neurons.
nlohmann::json heatmaps(const std::string& root, const std::string& source_dir, const nlohmann::json& correlations,
                        uint32_t grid, uint32_t layouts, sim::Task task, const std::vector<int32_t>& tip_visits,
                        host::ProgressLine* progress) {
  const std::string model = resolve_source_model(source_dir);
  constexpr uint32_t kBatch = 64;
  SourceFeatures source(model, "", kBatch);
  struct Space {
    std::string name;
    std::vector<uint8_t> memory;
    features::Projection p;
  };
  std::vector<Space> spaces;
  for (const char* name : {"sfa", "pca"}) {
    const std::string path = root + "/features/" + name + "/projection.sfb";
    if (!fs::exists(path)) continue;
    Space s;
    s.name = name;
    s.p = read_projection(path, &s.memory);
    spaces.push_back(std::move(s));
  }
  const uint32_t first = 20;
  // Full-layer neurons with max |r| against D(tip, goal) and D(tip, obstacle).
  uint32_t neuron[2] = {0, 0};
  for (const nlohmann::json& e : correlations["full"]["table"]) {
    if (!e.contains("unit")) continue;
    if (e["feature"] == "D(tip, goal)") neuron[0] = e["unit"].get<uint32_t>() - 1;
    if (e["feature"] == "D(tip, obstacle)") neuron[1] = e["unit"].get<uint32_t>() - 1;
  }
  const uint32_t per_space = first, n_units = static_cast<uint32_t>(spaces.size()) * per_space + 2;
  const size_t cells = static_cast<size_t>(grid) * grid;
  const char* const maps[3] = {"tip", "rel_goal", "rel_obstacle"};
  std::vector<double> sums(3 * n_units * cells, 0.0);
  std::vector<uint32_t> counts(3 * cells, 0);
  Pcg32 layout_rng(0x4ea7, 1);
  std::vector<sim::Config> lay = sim::sample_configs(task, layouts, layout_rng);
  Pcg32 rng(0x4ea7, 2);
  const double hx = sim::kTableHalfX, hy = sim::kTableHalfY, r = sim::kTipRadius;
  std::vector<sim::Frame> frames(kBatch);
  std::vector<const uint8_t*> ptrs(kBatch);
  std::vector<size_t> slot(kBatch);  // map * cells + cell
  uint32_t pending = 0;
  auto flush = [&] {
    if (!pending) return;
    std::vector<float> out(static_cast<size_t>(pending) * source.k());
    source.compute(ptrs.data(), pending, out.data());
    std::vector<float> y;
    for (uint32_t i = 0; i < pending; ++i) {
      const float* h = source.hidden() + static_cast<size_t>(i) * source.k();
      const size_t map = slot[i] / cells, cell = slot[i] % cells;
      uint32_t u = 0;
      for (const Space& s : spaces) {
        y.resize(s.p.output_dim);
        s.p.apply(h, y.data());
        for (uint32_t k = 0; k < per_space && k < s.p.output_dim; ++k, ++u)
          sums[(map * n_units + u) * cells + cell] += y[k];
        for (uint32_t k = s.p.output_dim; k < per_space; ++k) ++u;
      }
      sums[(map * n_units + u) * cells + cell] += h[neuron[0]];
      sums[(map * n_units + u + 1) * cells + cell] += h[neuron[1]];
      ++counts[map * cells + cell];
    }
    pending = 0;
  };
  sim::Rasterizer raster;
  // Distractors at fresh random places for every frame: a layout's fixed distractors would sit
  // under the tip at the same cells of every unit's map, a systematic artefact, not a response.
  auto render = [&](size_t map, size_t cell, sim::Vec2 tip, sim::Vec2 goal, const sim::ObstacleShape& obstacle) {
    sim::DynamicScene scene;
    scene.tip = tip;
    for (sim::Vec2& d : scene.distractors)
      d = {rng.uniform_double(-hx + sim::kDistractorRadius, hx - sim::kDistractorRadius),
           rng.uniform_double(-hy + sim::kDistractorRadius, hy - sim::kDistractorRadius)};
    for (sim::Rgb& col : scene.distractor_colours) col = sim::Rgb{128, 0, 128};
    if (!sim::ur10_inverse_tool_down(tip, &scene.joints).is_ok()) return;
    raster.set_static_scene(obstacle, goal);
    raster.render(scene, &frames[pending]);
    ptrs[pending] = frames[pending].data();
    slot[pending] = map * cells + cell;
    if (++pending == kBatch) flush();
  };
  auto on_table = [&](sim::Vec2 p, double margin) {
    return std::fabs(p.x) <= hx - margin && std::fabs(p.y) <= hy - margin;
  };
  for (uint32_t l = 0; l < layouts; ++l) {
    const sim::Config& c = lay[l];
    const sim::ObstacleShape obstacle = sim::make_obstacle(task, c.obstacle_position, c.obstacle_angle);
    for (size_t cell = 0; cell < cells; ++cell) {
      const double fx = (static_cast<double>(cell % grid) + 0.5) / grid, fy = (static_cast<double>(cell / grid) + 0.5) / grid;
      // Row 0 is the far edge (+y), as in the camera image. The tip lies anywhere in its cell
      // (uniform), so that a cell averages the response over its area: at one fixed point per
      // cell the map samples the network's pixel-level response at that exact point, and a
      // sharp one makes a single cell stand out in every unit's map.
      const double jx = rng.uniform_double(-0.5, 0.5) / grid, jy = rng.uniform_double(-0.5, 0.5) / grid;
      const sim::Vec2 tip{-hx + 2 * hx * (fx + jx), hy - 2 * hy * (fy + jy)};
      // A tip within reach of the layout's goal is a state the policy never acts in (the episode
      // ends there) and hides the marker: left out, or the layout's goal cells stand out in
      // every unit's map.
      if (on_table(tip, r) && !sim::disc_intersects(tip, r, obstacle) &&
          sim::distance(tip, c.goal) >= sim::kGoalReachedDistance)
        render(0, cell, tip, c.goal, obstacle);
      const sim::Vec2 offset{-0.5 + fx, 0.5 - fy};
      for (int attempt = 0; attempt < 20; ++attempt) {  // a tip with tip + offset on the table
        const sim::Vec2 t{rng.uniform_double(-hx + r, hx - r), rng.uniform_double(-hy + r, hy - r)};
        if (!on_table(t + offset, sim::kGoalRadius) || sim::disc_intersects(t, r, obstacle)) continue;
        render(1, cell, t, t + offset, obstacle);
        break;
      }
      for (int attempt = 0; attempt < 20; ++attempt) {  // the obstacle's centroid at tip + offset
        const sim::Vec2 t{rng.uniform_double(-hx + r, hx - r), rng.uniform_double(-hy + r, hy - r)};
        if (!on_table(t + offset, 0.0)) continue;
        const sim::ObstacleShape moved = sim::make_obstacle(task, t + offset, c.obstacle_angle);
        if (sim::disc_intersects(t, r, moved)) continue;
        render(2, cell, t, c.goal, moved);
        break;
      }
    }
    if (progress) {
      char line[96];
      std::snprintf(line, sizeof(line), "analyze: heatmap layouts %u/%u", l + 1, layouts);
      progress->update(line);
    }
  }
  flush();
  nlohmann::json out = {{"grid", grid},
                        {"layouts", layouts},
                        {"units_per_projection", per_space},
                        {"neurons", {{"D(tip, goal)", neuron[0] + 1}, {"D(tip, obstacle)", neuron[1] + 1}}},
                        {"extent", {{"tip", {-hx, hx, -hy, hy}}, {"rel_goal", {-0.5, 0.5, -0.5, 0.5}},
                                    {"rel_obstacle", {-0.5, 0.5, -0.5, 0.5}}}},
                        {"files", nlohmann::json::object()}};
  for (size_t map = 0; map < 3; ++map) {
    uint32_t u = 0;
    auto write = [&](const std::string& name, uint32_t count) {
      std::vector<float> m(static_cast<size_t>(count) * cells, std::numeric_limits<float>::quiet_NaN());
      for (uint32_t k = 0; k < count; ++k, ++u)
        for (size_t cell = 0; cell < cells; ++cell) {
          // A cell at the table's edge holds the tip only for the few positions of its area that
          // are reachable: with fewer than a quarter of the layouts' samples it is left blank
          // rather than drawn from a handful of frames.
          const uint32_t c = counts[map * cells + cell];
          if (c && c * 4 >= layouts) m[k * cells + cell] = static_cast<float>(sums[(map * n_units + u) * cells + cell] / c);
        }
      const std::string file = std::string("heatmap_") + maps[map] + "_" + name + ".npy";
      host::write_npy<float>(root + "/analysis/" + file, {count, grid, grid}, m.data());
      out["files"][maps[map]][name] = file;
    };
    for (const Space& s : spaces) write(s.name, per_space);
    write("neurons", 2);
    std::vector<int32_t> c(cells);
    for (size_t cell = 0; cell < cells; ++cell) c[cell] = static_cast<int32_t>(counts[map * cells + cell]);
    const std::string file = std::string("heatmap_") + maps[map] + "_samples.npy";
    host::write_npy<int32_t>(root + "/analysis/" + file, {grid, grid}, c.data());
    out["files"][maps[map]]["samples"] = file;
  }
  host::write_npy<int32_t>(root + "/analysis/heatmap_tip_visits.npy", {grid, grid}, tip_visits.data());
  out["files"]["tip"]["visits"] = "heatmap_tip_visits.npy";
  return out;
}

// One blocked and one free test episode of the source, played as `slowfeat render` plays a
// policy (its best checkpoint, its evaluation epsilon, env seed 1): the first configuration of
// each kind in the source's test set. Strips and GIFs under analysis/; what they show in the
// returned list. A kept root (tools/results/keep_results.py) has no configs/: the set is drawn
// again from the settings the source recorded, as its training drew it.
nlohmann::json source_episodes(const std::string& source_dir, const std::string& out_dir) {
  PlayablePolicy policy = load_playable_policy(source_dir);
  const std::vector<sim::Config> test =
      config_sets_of(train_config_from_json(read_json_file(source_dir + "/run.json")["config"], source_dir + "/run.json"),
                     nullptr)
          .test;
  nlohmann::json out = nlohmann::json::array();
  bool done[2] = {false, false};
  for (size_t i = 0; i < test.size() && !(done[0] && done[1]); ++i) {
    const PlayedEpisode ep = play_episode(*policy.policy, test[i], 1, policy.epsilon, Pcg32(1, 11), Pcg32(1, 7));
    if (done[ep.blocked_at_start]) continue;
    done[ep.blocked_at_start] = true;
    const std::string kind = ep.blocked_at_start ? "blocked" : "free";
    std::vector<sim::Frame> frames;
    const size_t steps = ep.actions.size();
    for (size_t t = 0; t <= steps; ++t)
      if (t % 2 == 0 || t == steps) frames.push_back(ep.frames[t]);
    sim::write_episode_strip(out_dir + "/fig_source_episode_" + kind + ".png", frames, 10, 2);
    sim::write_episode_gif(out_dir + "/source_episode_" + kind + ".gif", frames, 2, 20);
    out.push_back({{"kind", kind}, {"test_config", i}, {"steps", steps}, {"path_pct", ep.path_pct()},
                   {"reached", ep.terminated}, {"return", ep.ret}});
  }
  return out;
}

nlohmann::json resources(const ExperimentProfile& p, const std::string& root) {
  const nn::CnnShape src = p.source.shape();
  nlohmann::json out = nlohmann::json::array();
  for (const std::string& mode : p.mode_list()) {
    if (mode == "controller") {
      // The on-device learner's costs, as its runs recorded them (train_summary.json "controller",
      // controller/controller_run.h): the first finished controller run of the grid.
      nlohmann::json c;
      std::error_code ec;
      if (fs::is_directory(root + "/targets", ec))
        for (const fs::directory_entry& e : fs::directory_iterator(root + "/targets"))
          if (e.path().filename().string().rfind("controller-", 0) == 0 && fs::exists(e.path() / "train_summary.json")) {
            const nlohmann::json t = read_json_file((e.path() / "train_summary.json").string());
            if (t.contains("controller")) {
              c = t["controller"];
              break;
            }
          }
      const nn::CnnShape none = p.target.shape();
      nlohmann::json row = {{"mode", mode}, {"k", p.target.controller.k}, {"network_params", 0},
                            {"train_every", p.target.controller.train_every},
                            {"none_network_params", none.param_count()}};
      if (!c.is_null()) {
        row["last_layer_inputs"] = p.target.controller.k;
        row["last_layer_params"] = c["head_params"];
        row["last_layer_bytes_f32"] = 4 * c["head_params"].get<uint64_t>();
        row["last_layer_macs"] = c["gradient_step_macs"];
        row["transfer_map_params"] = c["incsfa_state_floats"];
        row["transfer_map_bytes_f32"] = 4 * c["incsfa_state_floats"].get<uint64_t>();
        row["transfer_map_macs"] = c["incsfa_macs_per_step"];
        row["frozen_source_macs"] = c["backbone_macs"];
        row["controller"] = c;
      }
      out.push_back(row);
      continue;
    }
    const uint32_t k = mode == "none" ? 0 : mode == "full" ? src.hidden : p.k;
    const nn::CnnShape target = nn::with_extra(p.target.shape(), k);
    const uint64_t head = static_cast<uint64_t>(target.actions) * target.head_in();
    const uint64_t map_params = mode == "none" ? 0 : mode == "full" ? 0 : static_cast<uint64_t>(k) * src.hidden + src.hidden;
    const uint64_t map_macs = mode == "none" || mode == "full" ? 0 : static_cast<uint64_t>(k) * src.hidden;
    const uint64_t source_macs = mode == "none" ? 0 : src.macs_per_frame() - static_cast<uint64_t>(src.actions) * src.head_in();
    out.push_back({{"mode", mode},
                   {"k", k},
                   {"target_hidden", target.hidden},
                   {"last_layer_inputs", target.head_in()},
                   {"last_layer_params", head + target.actions},
                   {"last_layer_bytes_f32", 4 * (head + target.actions)},
                   {"last_layer_macs", head},
                   {"transfer_map_params", map_params},
                   {"transfer_map_bytes_f32", 4 * map_params},
                   {"transfer_map_macs", map_macs},
                   {"frozen_source_macs", source_macs},
                   {"network_params", target.param_count()}});
  }
  return out;
}

}  // namespace

nlohmann::json analyze_root(const std::string& root, host::ProgressLine* progress, const std::string& source) {
  RunDir dir(root);
  const nlohmann::json manifest = dir.read_manifest();
  if (manifest.value("stage", "") != "experiment")
    throw std::runtime_error(root + " is not a run root of slowfeat run/plan (stage '" + manifest.value("stage", "") + "')");
  const ExperimentProfile profile = profile_from_json(manifest["config"], root + "/run.json");
  enable_flush_to_zero();
  host::make_directories(root + "/analysis");
  nlohmann::json a = {{"format", "slowfeat.analysis"}, {"version", 1}, {"profile", manifest["config"]}};
  nlohmann::json reference;
  a["runs"] = transfer_runs(root, &reference);
  a["reference"] = reference;
  // The source: the root's own source run, or the trained one the profile names.
  const std::string source_dir =
      !source.empty() ? source : (profile.source_model.empty() ? root + "/source" : absolute_source(profile.source_model));
  if (!profile.source_model.empty() && !fs::exists(source_dir))
    throw std::runtime_error(root + ": its source model " + source_dir + " does not exist here (source_model '" +
                             profile.source_model + "' is resolved against the working directory; pass its path)");
  const bool source_evaluated = fs::exists(source_dir + "/evaluation.json");
  if (source_evaluated) {
    const nlohmann::json ev = read_json_file(source_dir + "/evaluation.json");
    a["source"] = {{"best_episode", ev["best_episode"]}, {"test", ev["test"]}, {"reference", ev["reference"]},
                   {"curve", ev["checkpoints"]}};
    a["source"]["played_episodes"] = source_episodes(source_dir, root + "/analysis");
    // A source trained elsewhere (source_model): where it is and how long it trained, for the
    // report's header and its learning curve.
    if (!profile.source_model.empty()) {
      a["source"]["model"] = profile.source_model;
      a["source"]["dir"] = source_dir;
      if (fs::exists(source_dir + "/run.json"))
        a["source"]["episodes"] = read_json_file(source_dir + "/run.json")["config"].value("episodes", 0u);
    }
  }
  // Correlations over the activation dataset.
  if (dir.exists("collect/collect.json")) {
    const nlohmann::json cj = read_json_file(root + "/collect/collect.json");
    const size_t rows = cj["rows"].get<size_t>(), h = cj["hidden_units"].get<size_t>();
    const std::string c = root + "/collect/";
    const std::vector<float> hidden = npy_vector<float>(c + "hidden.npy", rows, h);
    const std::vector<double> joints = npy_vector<double>(c + "joints.npy", rows, 6);
    const std::vector<double> dg = npy_vector<double>(c + "d_tip_goal.npy", rows, 1);
    const std::vector<double> dob = npy_vector<double>(c + "d_tip_obstacle.npy", rows, 1);
    const std::vector<uint8_t> blocked = npy_vector<uint8_t>(c + "path_blocked.npy", rows, 1);
    const std::vector<double> goal = npy_vector<double>(c + "goal.npy", rows, 2);
    a["collect"] = cj;
    a["collect"].erase("hidden_moments");  // 2 x 512 numbers that only collect compares
    nlohmann::json corr;
    corr["full"] = {{"units", h}, {"table", correlation_table(hidden, rows, h, joints, dg, dob, blocked)}};
    for (const char* m : {"pca", "sfa", "incsfa"}) {
      const std::string f = root + "/features/" + m + "/features.npy";
      if (!fs::exists(f)) continue;
      const host::NpyArray arr = host::read_npy(f);
      if (arr.shape.size() != 2 || arr.shape[0] != rows) throw std::runtime_error(f + ": not " + std::to_string(rows) + " rows");
      const size_t k = arr.shape[1];
      const float* p = arr.data<float>(f);
      corr[m] = {{"units", k}, {"table", correlation_table(std::vector<float>(p, p + rows * k), rows, k, joints, dg, dob, blocked)}};
    }
    a["correlations"] = corr;
    if (source_evaluated)
      a["heatmaps"] = heatmaps(root, source_dir, corr, profile.heatmap_grid, profile.heatmap_layouts,
                               profile.source.task_enum(), dataset_tip_visits(joints, goal, dg, profile.heatmap_grid),
                               progress);
  }
  a["resources"] = resources(profile, root);
  host::write_text_atomic(root + "/analysis/analysis.json", a.dump(1) + "\n");
  return a;
}

}  // namespace experiment
}  // namespace sf

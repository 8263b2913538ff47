#include "slowfeat/experiment/report.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "slowfeat/experiment/profile.h"
#include "slowfeat/experiment/run_dir.h"
#include "slowfeat/experiment/protocol.h"
#include "slowfeat/experiment/statistics.h"
#include "slowfeat/host/files.h"

namespace fs = std::filesystem;

namespace sf {
namespace experiment {
namespace {

std::vector<double> values(const nlohmann::json& j) { return j.get<std::vector<double>>(); }

std::string fmt(double v, int digits = 1) {
  if (!std::isfinite(v)) return "n/a";
  char b[32];
  std::snprintf(b, sizeof(b), "%.*f", digits, v);
  return b;
}

std::string fmt_p(double p) {
  char b[32];
  if (p < 0.001)
    std::snprintf(b, sizeof(b), "%.1e", p);
  else
    std::snprintf(b, sizeof(b), "%.3f", p);
  return b;
}

// The paper's numbers (Ahmetoglu et al.): Welch p of SFA vs full per N, and its table of
// the max |r| per high-level feature (full / PCA / SFA, value and unit).
const std::map<uint32_t, double> kPaperSfaVsFullP = {{50, 0.082}, {100, 0.022}, {200, 0.041}};
struct PaperCorr {
  const char* feature;
  double full, pca, sfa;
  int full_unit, pca_unit, sfa_unit;
};
const PaperCorr kPaperCorr[9] = {{"joint 1", 0.69, 0.74, 0.77, 297, 2, 1},
                                 {"joint 2", 0.55, 0.49, 0.58, 249, 5, 3},
                                 {"joint 3", 0.55, 0.50, 0.59, 249, 5, 3},
                                 {"joint 4", 0.56, 0.52, 0.61, 249, 5, 3},
                                 {"joint 5", 0.38, 0.20, 0.19, 471, 3, 2},
                                 {"joint 6", 0.69, 0.74, 0.77, 297, 2, 1},
                                 {"D(tip, goal)", 0.35, 0.26, 0.26, 303, 2, 2},
                                 {"D(tip, obstacle)", 0.48, 0.47, 0.40, 147, 3, 3},
                                 {"path blocked", 0.35, 0.38, 0.25, 147, 3, 2}};

bool run_plot(const std::string& root, std::string* error) {
  return run_plot_script("report_figures.py", {root}, error);
}


// The controller mode's resources (analysis.json "resources", from its runs' train_summary.json)
// beside the measured Cortex-M7 figures of models/controller_m7.json (slowfeat hil).
std::string controller_resources_markdown(const nlohmann::json& r) {
  std::ostringstream md;
  md << "\n### The on-device learner (mode controller)\n\n";
  if (!r.contains("controller")) {
    md << "No finished controller run in this root yet.\n";
    return md.str();
  }
  const nlohmann::json& c = r["controller"];
  const double none = r["none_network_params"].get<double>();
  const uint64_t learn = c["learnable_params"].get<uint64_t>();
  md << "No new network: the frozen int8 source backbone (" << c["backbone_macs"] << " MACs per frame, "
     << c["backbone_weight_bytes"] << " bytes of int8 weights in flash), IncSFA learning online (k = " << r["k"]
     << ") and a float head trained from a ring of " << c["ring_transitions"] << " transitions.\n\n"
     << "| quantity | value |\n| --- | --- |\n"
     << "| learnable parameters | " << learn << " = head " << c["head_params"] << " (gradient) + IncSFA state "
     << c["incsfa_state_floats"] << " (online); " << fmt(100.0 * learn / none, 2) << " % of the none mode's network ("
     << r["none_network_params"] << "); the head alone " << fmt(100.0 * c["head_params"].get<double>() / none, 3)
     << " % |\n"
     << "| RAM of the learner on the board | " << c["ram_bytes"] << " bytes = learner arena " << c["learner_arena_bytes"]
     << " + int8 inference arena " << c["inference_arena_bytes"] << " + frame " << c["frame_bytes"]
     << " (target: all learner state in 262,144) |\n"
     << "| MACs per step | " << c["macs_per_step"] << " (backbone " << c["backbone_macs"] << ", IncSFA "
     << c["incsfa_macs_per_step"] << ", a gradient step of " << c["gradient_step_macs"] << " every " << r["train_every"]
     << " steps) |\n";
  const std::string m7 = std::string(SLOWFEAT_SOURCE_DIR) + "/models/controller_m7.json";
  if (fs::exists(m7)) {
    const nlohmann::json j = read_json_file(m7);
    for (const auto& [name, b] : j["backbones"].items())
      md << "| M7 instructions per step, " << name << " backbone (measured, `slowfeat hil`) | learning step "
         << b["learning_step_max"] << " = " << fmt(b["learning_step_max"].get<double>() / 600e3, 2)
         << " ms at 600 MHz; whole step (inference + learning) mean " << b["step_mean"] << ", worst " << b["step_max"]
         << " = " << fmt(600e6 / b["step_max"].get<double>(), 0) << " Hz control rate |\n";
  }
  return md.str();
}

}  // namespace

std::string seed_means_text(const nlohmann::json& cell) {
  const nlohmann::json& means = cell.at("path_seed_means");
  if (means.size() < 2) return "";
  std::string out = "per seed ";
  for (size_t i = 0; i < means.size(); ++i) out += (i ? " / " : "") + fmt(means[i].get<double>());
  return out + "; ";
}

nlohmann::json transfer_statistics(const nlohmann::json& runs, const std::vector<std::string>& modes,
                                   const std::vector<uint32_t>& configs) {
  nlohmann::json out = nlohmann::json::object();
  for (uint32_t n : configs) {
    nlohmann::json cell = nlohmann::json::object();
    std::map<std::string, std::vector<double>> pooled, seed_means;
    for (const std::string& m : modes) {
      std::vector<double> pool, success, blocked, free_, curve_eps;
      std::vector<std::pair<uint32_t, double>> by_seed;  // (seed, its test mean)
      std::map<uint32_t, std::vector<double>> curve;     // episode -> per-seed test means
      for (const nlohmann::json& r : runs) {
        if (r["mode"] != m || r["N"].get<uint32_t>() != n) continue;
        const std::vector<double> t = values(r["test_path"]);
        pool.insert(pool.end(), t.begin(), t.end());
        by_seed.emplace_back(r.value("seed", 0u), mean_of(t));
        const std::vector<double> s = values(r["test_success"]), b = values(r["test_path_blocked"]),
                                  f = values(r["test_path_free"]);
        success.insert(success.end(), s.begin(), s.end());
        blocked.insert(blocked.end(), b.begin(), b.end());
        free_.insert(free_.end(), f.begin(), f.end());
        for (const nlohmann::json& c : r["curve"]) curve[c["episode"].get<uint32_t>()].push_back(c["test_path_mean"].get<double>());
      }
      if (by_seed.empty()) continue;
      // In seed order, whatever the order of the roots and runs (the report lists them so).
      std::stable_sort(by_seed.begin(), by_seed.end(),
                       [](const auto& a, const auto& b) { return a.first < b.first; });
      std::vector<double> means;
      std::vector<uint32_t> seed_ids;
      for (const auto& [seed, mean] : by_seed) {
        seed_ids.push_back(seed);
        means.push_back(mean);
      }
      nlohmann::json c = {{"seeds", by_seed.size()},
                          {"seed_ids", seed_ids},
                          {"results", pool.size()},
                          {"path_mean", mean_of(pool)},
                          {"path_std", sample_std(pool)},
                          {"path_seed_means", means},
                          {"path_seed_std", sample_std(means)},
                          {"success_mean", mean_of(success)},
                          {"path_blocked_mean", mean_of(blocked)},
                          {"path_free_mean", mean_of(free_)}};
      c["curve"] = nlohmann::json::array();
      for (const auto& [ep, v] : curve) c["curve"].push_back({{"episode", ep}, {"mean", mean_of(v)}, {"seed_std", sample_std(v)}});
      cell[m] = c;
      pooled[m] = pool;
      seed_means[m] = means;
    }
    nlohmann::json tests = nlohmann::json::array();
    for (size_t i = 0; i < modes.size(); ++i)
      for (size_t j = i + 1; j < modes.size(); ++j) {
        const std::string& a = modes[i];
        const std::string& b = modes[j];
        if (!pooled.count(a) || !pooled.count(b)) continue;
        nlohmann::json t = {{"a", a}, {"b", b}, {"mean_a", mean_of(pooled[a])}, {"mean_b", mean_of(pooled[b])}};
        auto put = [&t](const char* key, const WelchResult& w) {
          if (w.defined)
            t[key] = {{"t", w.t}, {"df", w.df}, {"p", w.p}, {"diff", w.diff}, {"ci", {w.ci_low, w.ci_high}}};
        };
        put("pooled", welch_t_test(pooled[a], pooled[b]));
        put("seeds", welch_t_test(seed_means[a], seed_means[b]));
        tests.push_back(t);
      }
    // Holm across the pairs tested at this N, separately for the two ways of testing.
    for (const char* key : {"pooled", "seeds"}) {
      std::vector<double> p;
      for (const nlohmann::json& t : tests)
        if (t.contains(key)) p.push_back(t[key]["p"].get<double>());
      const std::vector<double> adj = holm_adjust(p);
      size_t i = 0;
      for (nlohmann::json& t : tests)
        if (t.contains(key)) t[key]["p_holm"] = adj[i++];
    }
    out[std::to_string(n)] = {{"modes", cell}, {"welch", tests}};
  }
  return out;
}

ReportOutcome write_report(const std::vector<std::string>& roots, const std::string& out_root_in) {
  if (roots.empty()) throw std::invalid_argument("report: no run root given");
  const std::string out_root = out_root_in.empty() ? roots[0] : out_root_in;
  ReportOutcome outcome;
  std::vector<nlohmann::json> analyses;
  for (const std::string& r : roots) {
    const std::string p = r + "/analysis/analysis.json";
    if (!fs::exists(p)) throw std::runtime_error(r + ": no analysis/analysis.json (run slowfeat analyze " + r + " first)");
    analyses.push_back(read_json_file(p));
  }
  const nlohmann::json& a0 = analyses[0];
  // The roots must share the settings that make their runs comparable (the seeds may differ).
  auto comparable = [](nlohmann::json p) {
    p.erase("grid");
    return p;
  };
  for (size_t i = 1; i < analyses.size(); ++i) {
    const auto diff = differing_keys(comparable(a0["profile"]), comparable(analyses[i]["profile"]));
    if (!diff.empty()) {
      std::string m = roots[i] + " was run with other settings than " + roots[0] + ":";
      for (const std::string& d : diff) m += "\n  " + d;
      throw std::runtime_error(m);
    }
  }
  // Merge runs; the same (mode, N, seed) twice is one run.
  nlohmann::json runs = nlohmann::json::array();
  std::set<std::string> seen;
  for (size_t i = 0; i < analyses.size(); ++i)
    for (nlohmann::json r : analyses[i]["runs"]) {
      const std::string key = r["mode"].get<std::string>() + "/" + r["N"].dump() + "/" + r["seed"].dump();
      if (!seen.insert(key).second) {
        outcome.warnings.push_back(roots[i] + ": " + key + " appears in an earlier root too; the first one is used");
        continue;
      }
      r["root"] = roots[i];
      runs.push_back(r);
    }
  const ExperimentProfile profile = profile_from_json(a0["profile"], roots[0] + "/run.json");
  std::vector<std::string> modes = profile.mode_list();
  std::set<uint32_t> nset;
  for (const nlohmann::json& r : runs) nset.insert(r["N"].get<uint32_t>());
  const std::vector<uint32_t> configs(nset.begin(), nset.end());
  const nlohmann::json stats = transfer_statistics(runs, modes, configs);
  // Seeds finished in the fullest and emptiest cell (a campaign's partial grid has fewer than
  // planned; roots merged from several machines may have more).
  uint32_t seeds_least = UINT32_MAX, seeds_most = 0;
  for (const auto& [n, cell] : stats.items())
    for (const auto& [m, c] : cell["modes"].items()) {
      seeds_least = std::min(seeds_least, c["seeds"].get<uint32_t>());
      seeds_most = std::max(seeds_most, c["seeds"].get<uint32_t>());
    }
  if (seeds_most == 0) seeds_least = 0;
  host::make_directories(out_root + "/analysis");
  nlohmann::json sj = {{"format", "slowfeat.statistics"}, {"version", 1}, {"roots", roots},
                       {"modes", modes},  {"configs", configs},          {"transfer", stats},
                       {"reference", a0["reference"]}, {"runs", runs}};
  host::write_text_atomic(out_root + "/analysis/statistics.json", sj.dump(1) + "\n");
  if (out_root != roots[0]) {
    // Figures read the first root's analysis (correlations, heatmaps) beside the merged statistics;
    // the source's played episodes are drawn by the analysis, copied as they are.
    host::write_text_atomic(out_root + "/analysis/analysis.json", a0.dump(1) + "\n");
    for (const fs::directory_entry& e : fs::directory_iterator(roots[0] + "/analysis"))
      if (e.path().extension() == ".npy" || e.path().filename().string().find("source_episode_") != std::string::npos)
        fs::copy_file(e.path(), out_root + "/analysis/" + e.path().filename().string(), fs::copy_options::overwrite_existing);
  }
  std::string error;
  if (!run_plot(out_root, &error)) {
    outcome.figures_error = error;
    outcome.warnings.push_back("figures were not drawn: " + error);
  }

  auto ref_mean = [&](const char* name) {
    return a0["reference"].is_null() ? NAN : mean_of(values(a0["reference"][name]["test_path"]));
  };
  std::ostringstream md;
  md << "# slowfeat report: slow-feature skill transfer on the planar UR10 twin\n\n";
  md << "Profile **" << profile.name << "** (" << roots.size() << " run root" << (roots.size() > 1 ? "s" : "") << ": ";
  for (size_t i = 0; i < roots.size(); ++i) md << (i ? ", " : "") << "`" << roots[i] << "`";
  const bool own_source = profile.source_model.empty();
  if (own_source)
    md << "). Source: " << profile.source.episodes << " episodes on the primary task (a fresh configuration every "
       << "episode)";
  else
    md << "). Source: the trained source `" << profile.source_model << "`"
       << (a0.contains("source") && a0["source"].contains("episodes")
               ? " (" + std::to_string(a0["source"]["episodes"].get<unsigned>()) + " episodes on the primary task)"
               : std::string());
  md << "; transfer runs: " << profile.target.episodes << " episodes on the secondary (L-shaped) task with N "
     << "training configurations, " << profile.target.evaluation.test_results << " test results of "
     << profile.target.evaluation.test_configs << " unseen configurations at the best of every "
     << profile.target.checkpoint_every << "-episode checkpoint by " << profile.target.evaluation.validation_results
     << " validation results (epsilon " << fmt(profile.target.dqn.eval_epsilon, 2) << "); k = " << profile.k
     << " transferred PCA / SFA / IncSFA features; seeds per cell: " << profile.seeds;
  if (seeds_least < profile.seeds)
    md << " (finished so far: " << seeds_least << (seeds_most > seeds_least ? "-" + std::to_string(seeds_most) : std::string())
       << " per cell; the grid is partial, the tables say how many seeds each cell holds)";
  md << ".\n\n";
  for (const std::string& w : outcome.warnings) md << "> warning: " << w << "\n\n";

  md << "## Transfer performance (the paper's main figure)\n\n";
  md << "![% path covered vs number of configurations](analysis/fig_transfer_vs_configs.png)\n\n";
  md << "Test % of the path covered towards the goal, mean ± standard deviation over the pooled test results "
        "(seeds x results); with several seeds each seed's mean, in seed order; success rate and the "
        "blocked / free split beside it.\n\n| mode |";
  for (uint32_t n : configs) md << " N = " << n << " |";
  md << "\n| --- |";
  for (size_t i = 0; i < configs.size(); ++i) md << " --- |";
  md << "\n";
  for (const std::string& m : modes) {
    md << "| " << m << " |";
    for (uint32_t n : configs) {
      const nlohmann::json& c = stats[std::to_string(n)]["modes"];
      if (!c.contains(m)) {
        md << " — |";
        continue;
      }
      const uint32_t k = c[m]["seeds"].get<uint32_t>();
      md << " " << fmt(c[m]["path_mean"].get<double>()) << " ± " << fmt(c[m]["path_std"].get<double>())
         << " ("
         << (k < profile.seeds ? std::to_string(k) + " of " + std::to_string(profile.seeds) + " seeds; "
                               : std::string())
         << seed_means_text(c[m]) << "success " << fmt(c[m]["success_mean"].get<double>()) << ", blocked "
         << fmt(c[m]["path_blocked_mean"].get<double>()) << " / free "
         << fmt(c[m]["path_free_mean"].get<double>()) << ") |";
    }
    md << "\n";
  }
  md << "| random policy |";
  for (size_t i = 0; i < configs.size(); ++i) md << " " << fmt(ref_mean("random")) << " |";
  md << "\n| scripted policy |";
  for (size_t i = 0; i < configs.size(); ++i) md << " " << fmt(ref_mean("scripted")) << " |";
  md << "\n\n";

  md << "### Welch's t-test between modes\n\n"
        "Two-sided p-values, Holm-corrected across the pairs tested at each N (in parentheses), and the "
        "difference of the means (first mode minus second, points of % path) with its 95 % confidence interval. "
        "First over the pooled test results (seeds x results), as the paper computes them, then over the per-seed "
        "means (a seed is one training run: the honest unit when the seeds differ more than the results of one "
        "run). The paper: SFA vs full p = 0.082 (N = 50), 0.022 (N = 100), 0.041 (N = 200).\n\n";
  for (const char* key : {"pooled", "seeds"}) {
    md << (std::string(key) == "pooled" ? "Pooled test results:\n\n" : "Per-seed means:\n\n") << "| pair |";
    for (uint32_t n : configs) md << " N = " << n << " |";
    md << "\n| --- |";
    for (size_t i = 0; i < configs.size(); ++i) md << " --- |";
    md << "\n";
    for (size_t i = 0; i < modes.size(); ++i)
      for (size_t j = i + 1; j < modes.size(); ++j) {
        md << "| " << modes[i] << " vs " << modes[j] << " |";
        for (uint32_t n : configs) {
          std::string cellv = " — ";
          for (const nlohmann::json& t : stats[std::to_string(n)]["welch"]) {
            if (t["a"] != modes[i] || t["b"] != modes[j]) continue;
            if (!t.contains(key)) {
              cellv = " n/a ";
              continue;
            }
            const nlohmann::json& w = t[key];
            const double d = w["diff"].get<double>();
            cellv = " " + fmt_p(w["p"].get<double>()) + " (" + fmt_p(w["p_holm"].get<double>()) + "); " +
                    (d >= 0 ? "+" : "") + fmt(d) + " [" + fmt(w["ci"][0].get<double>()) + ", " +
                    fmt(w["ci"][1].get<double>()) + "]";
            if (std::string(key) == "pooled" &&
                ((modes[i] == "full" && modes[j] == "sfa") || (modes[i] == "sfa" && modes[j] == "full")) &&
                kPaperSfaVsFullP.count(n))
              cellv += "; paper " + fmt_p(kPaperSfaVsFullP.at(n));
          }
          md << cellv << " |";
        }
        md << "\n";
      }
    md << "\n";
  }
  md << "![learning curves](analysis/fig_curves.png)\n\n";

  // Source policy. A source trained elsewhere has its learning curve copied beside the figures,
  // so that the report shows it wherever the source lies.
  std::string source_curve = "source/evaluation/learning_curve.png";
  if (a0.contains("source") && a0["source"].contains("dir")) {
    const std::string png = a0["source"]["dir"].get<std::string>() + "/evaluation/learning_curve.png";
    std::error_code ec;
    if (fs::exists(png, ec)) {
      source_curve = "analysis/fig_source_learning_curve.png";
      fs::copy_file(png, out_root + "/" + source_curve, fs::copy_options::overwrite_existing);
    }
  }
  if (a0.contains("source")) {
    const nlohmann::json& s = a0["source"];
    md << "## The source policy (primary task)\n\n"
       << "Best checkpoint by validation: episode " << s["best_episode"] << ". Test (unseen configurations): "
       << fmt(s["test"]["all"]["path_pct"]["mean"].get<double>()) << " % of the path (blocked "
       << fmt(s["test"]["blocked"]["path_pct"]["mean"].get<double>()) << " / free "
       << fmt(s["test"]["free"]["path_pct"]["mean"].get<double>()) << "), success "
       << fmt(s["test"]["all"]["success_pct"]["mean"].get<double>()) << " % (blocked "
       << fmt(s["test"]["blocked"]["success_pct"]["mean"].get<double>()) << " / free "
       << fmt(s["test"]["free"]["success_pct"]["mean"].get<double>()) << "); random policy "
       << fmt(s["reference"]["random"]["test"]["all"]["path_pct"]["mean"].get<double>()) << " %, scripted "
       << fmt(s["reference"]["scripted"]["test"]["all"]["path_pct"]["mean"].get<double>()) << " %.\n\n"
       << "![source learning curve](" << source_curve << ")\n\n";
    if (s.contains("played_episodes"))
      for (const nlohmann::json& e : s["played_episodes"]) {
        const std::string kind = e["kind"].get<std::string>();
        md << "A " << kind << " test configuration (test set index " << e["test_config"] << "), played by the source: "
           << e["steps"] << " steps, " << fmt(e["path_pct"].get<double>()) << " % of the path, goal "
           << (e["reached"].get<bool>() ? "reached" : "not reached") << " (every second frame; animation: `analysis/source_episode_"
           << kind << ".gif`).\n\n![source, a " << kind << " test episode](analysis/fig_source_episode_" << kind << ".png)\n\n";
      }
  }

  // Correlations.
  if (a0.contains("correlations")) {
    const nlohmann::json& c = a0["correlations"];
    md << "## Correlation with high-level task properties\n\n"
       << "Max |r| (Pearson) over the units of each representation, with the unit (1-based), over the "
       << (a0.contains("collect") ? a0["collect"]["rows"].dump() : std::string("?")) << " decisions of "
       << (a0.contains("collect") ? a0["collect"]["episodes"].dump() : std::string("?"))
       << " episodes of the frozen source policy; the paper's value / unit in brackets.\n\n"
       << "| feature | full (" << c["full"]["units"] << ") | PCA | SFA | IncSFA |\n| --- | --- | --- | --- | --- |\n";
    for (int f = 0; f < 9; ++f) {
      md << "| " << kPaperCorr[f].feature << " |";
      const double paper[3] = {kPaperCorr[f].full, kPaperCorr[f].pca, kPaperCorr[f].sfa};
      const int unit[3] = {kPaperCorr[f].full_unit, kPaperCorr[f].pca_unit, kPaperCorr[f].sfa_unit};
      int col = 0;
      for (const char* space : {"full", "pca", "sfa", "incsfa"}) {
        if (!c.contains(space)) {
          md << " — |";
          ++col;
          continue;
        }
        const nlohmann::json& e = c[space]["table"][static_cast<size_t>(f)];
        std::string cellv = e.contains("undefined") ? std::string("undefined (constant)")
                                                    : fmt(e["max_abs_r"].get<double>(), 2) + " / " + e["unit"].dump();
        if (col < 3) cellv += " (" + fmt(paper[col], 2) + " / " + std::to_string(unit[col]) + ")";
        md << " " << cellv << " |";
        ++col;
      }
      md << "\n";
    }
    for (const nlohmann::json& e : c["full"]["table"])
      if (e.contains("undefined")) md << "\n" << e["feature"].get<std::string>() << ": " << e["undefined"].get<std::string>() << ".";
    md << " Joint 6 equals joint 1 minus pi in this twin (the tool's yaw is fixed), so its row repeats joint 1's, as "
          "the paper's rows for joints 1 and 6 do.\n\n"
       << "![sorted correlations](analysis/fig_correlations.png)\n\n";
  }
  if (a0.contains("heatmaps")) {
    const nlohmann::json& h = a0["heatmaps"];
    md << "## Heatmaps of the first units\n\n"
       << "Mean response over " << h["layouts"] << " goal / obstacle layouts on a " << h["grid"] << " x " << h["grid"]
       << " grid (row 0 = the far edge, +y). Relative maps: the centre is zero offset.\n\n"
       << "![tip position](analysis/fig_heatmap_tip.png)\n\n![relative goal position](analysis/fig_heatmap_rel_goal.png)\n\n"
       << "![relative obstacle position](analysis/fig_heatmap_rel_obstacle.png)\n\n"
       << "Full-layer neurons most correlated with D(tip, goal) (unit " << h["neurons"]["D(tip, goal)"]
       << ") and D(tip, obstacle) (unit " << h["neurons"]["D(tip, obstacle)"] << "; the paper's 303 and 147):\n\n"
       << "![neurons](analysis/fig_neurons.png)\n\n";
  }
  // Resources.
  // The target network's hidden width, as the analysis recorded it.
  std::string hidden = "hidden";
  for (const nlohmann::json& r : a0["resources"])
    if (r.contains("target_hidden")) hidden = std::to_string(r["target_hidden"].get<uint64_t>());
  md << "## Resources per mode\n\nThe new network's last layer (FC (" << hidden
     << " + k) -> 9) and the frozen transfer map "
        "(projection; the frozen source network's forward runs for every mode but none).\n\n"
     << "| mode | k | last layer params | bytes (f32) | MACs | transfer map params | bytes (f32) | map MACs | frozen "
        "source MACs |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  const nlohmann::json* controller = nullptr;
  for (const nlohmann::json& r : a0["resources"]) {
    if (r["mode"] == "controller") {
      controller = &r;
      continue;
    }
    md << "| " << r["mode"].get<std::string>() << " | " << r["k"] << " | " << r["last_layer_params"] << " | "
       << r["last_layer_bytes_f32"] << " | " << r["last_layer_macs"] << " | " << r["transfer_map_params"] << " | "
       << r["transfer_map_bytes_f32"] << " | " << r["transfer_map_macs"] << " | " << r["frozen_source_macs"] << " |\n";
  }
  if (controller) md << controller_resources_markdown(*controller);

  // Where we agree with the paper and where we do not, from the numbers above.
  md << "\n## Our results against the paper's\n\n";
  std::vector<std::string> claims;
  for (uint32_t n : configs) {
    const nlohmann::json& c = stats[std::to_string(n)]["modes"];
    if (!c.contains("sfa") || !c.contains("full")) continue;
    const double d = c["sfa"]["path_mean"].get<double>() - c["full"]["path_mean"].get<double>();
    const nlohmann::json* pooled = nullptr;
    const nlohmann::json* by_seed = nullptr;
    for (const nlohmann::json& t : stats[std::to_string(n)]["welch"])
      if ((t["a"] == "full" && t["b"] == "sfa") || (t["a"] == "sfa" && t["b"] == "full")) {
        if (t.contains("pooled")) pooled = &t["pooled"];
        if (t.contains("seeds")) by_seed = &t["seeds"];
      }
    const uint32_t ks = c["sfa"]["seeds"].get<uint32_t>(), kf = c["full"]["seeds"].get<uint32_t>();
    std::string s = "at N = " + std::to_string(n) + " SFA " + (d >= 0 ? "beats" : "trails") + " full transfer by " +
                    fmt(std::fabs(d)) + " points";
    if (pooled) s += " (pooled results p = " + fmt_p((*pooled)["p"].get<double>()) + ", Holm " + fmt_p((*pooled)["p_holm"].get<double>());
    // The verdict rests on the training runs (seeds), not on the results of one run: with one
    // seed a side the pooled test sees only one run's spread.
    if (by_seed) {
      const double ph = (*by_seed)["p_holm"].get<double>();
      s += std::string(pooled ? "; " : " (") + "per-seed means p = " + fmt_p((*by_seed)["p"].get<double>()) + ", Holm " +
           fmt_p(ph) + " over " + std::to_string(ks) + " / " + std::to_string(kf) + " seeds: " +
           (ph < 0.05 ? "significant" : "not significant") + ")";
    } else {
      s += std::string(pooled ? "; " : " (") + std::to_string(ks) + " / " + std::to_string(kf) +
           " seeds: too few for the per-seed test, no ranking)";
    }
    if (kPaperSfaVsFullP.count(n)) s += " where the paper found SFA ahead with p = " + fmt_p(kPaperSfaVsFullP.at(n));
    claims.push_back(s + (d >= 0 ? " (agrees in direction)" : " (disagrees in direction)"));
  }
  for (uint32_t n : configs) {
    const nlohmann::json& c = stats[std::to_string(n)]["modes"];
    if (c.contains("none")) {
      std::string best = "none";
      for (const std::string& m : modes)
        if (c.contains(m) && c[m]["path_mean"].get<double>() > c[best]["path_mean"].get<double>()) best = m;
      claims.push_back("at N = " + std::to_string(n) + " the best mode is " + best + " (" +
                       fmt(c[best]["path_mean"].get<double>()) + " % vs " + fmt(c["none"]["path_mean"].get<double>()) +
                       " % without transfer)");
    }
  }
  md << "From the tables above, generated with the numbers: ";
  for (size_t i = 0; i < claims.size(); ++i) md << (i ? "; " : "") << claims[i];
  md << ". The paper reports SFA ahead of full, PCA and no transfer at 50-200 configurations with the advantage "
        "fading at 200; compare the direction and size of each difference above: with "
     << (seeds_least == seeds_most ? std::to_string(seeds_least) : std::to_string(seeds_least) + "-" + std::to_string(seeds_most))
     << " training seed(s) per cell, differences smaller than the spread between seeds are not "
        "evidence either way. The twin is not the paper's CoppeliaSim scene (docs/twin.md), joint 5 does not move "
        "here, and our source policy's quality (section above) bounds what its features can transfer.\n\n";
  md << "## Reproduce\n\n```sh\nslowfeat run --profile " << profile.name << " --out RUN_ROOT   # resumable\n"
     << "slowfeat report RUN_ROOT [MORE_ROOTS...]                # merge seeds run elsewhere\n```\n";
  host::write_text_atomic(out_root + "/report.md", md.str());
  outcome.report = out_root + "/report.md";
  for (const char* f : {"fig_transfer_vs_configs", "fig_curves", "fig_correlations", "fig_heatmap_tip",
                        "fig_heatmap_rel_goal", "fig_heatmap_rel_obstacle", "fig_neurons"})
    if (fs::exists(out_root + "/analysis/" + f + ".png")) outcome.figures.push_back(out_root + "/analysis/" + f + ".png");
  return outcome;
}

}  // namespace experiment
}  // namespace sf

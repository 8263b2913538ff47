// Welch's t-test, the t distribution, Pearson's r, the transfer statistics and the plan.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "slowfeat/experiment/plan.h"
#include "slowfeat/experiment/report.h"
#include "slowfeat/experiment/statistics.h"

namespace {

using namespace sf::experiment;

TEST(Welch, MatchesAHandComputedCase) {
  // a: mean 71.32, sample variance 2.007; b: mean 66.3667, sample variance 2.20667.
  // t = (71.32 - 66.3667) / sqrt(2.007/5 + 2.20667/6) = 5.647863
  // df = (0.4014 + 0.367778)^2 / (0.4014^2/4 + 0.367778^2/5) = 8.786747
  // p (two-sided, scipy.stats.ttest_ind(a, b, equal_var=False)) = 3.433257e-4.
  const std::vector<double> a = {71.2, 69.8, 72.5, 70.1, 73.0}, b = {65.3, 68.1, 66.0, 64.2, 67.7, 66.9};
  const WelchResult w = welch_t_test(a, b);
  ASSERT_TRUE(w.defined);
  EXPECT_NEAR(w.t, 5.647863479861423, 1e-9);
  EXPECT_NEAR(w.df, 8.786747467682389, 1e-9);
  EXPECT_NEAR(w.p, 0.000343325707074492, 1e-10);
  // The difference's 95 % interval: d +- t_{0.975, df} * se, t from scipy.stats.t.ppf(0.975, df).
  const double se = std::sqrt(2.007 / 5 + 2.2066666666666666 / 6);
  EXPECT_NEAR(w.diff, 71.32 - 66.36666666666667, 1e-9);
  EXPECT_NEAR(w.ci_high - w.diff, 2.2705539158012717 * se, 1e-7);
  EXPECT_NEAR(w.diff - w.ci_low, 2.2705539158012717 * se, 1e-7);
  // Symmetric in its arguments up to the sign of t.
  EXPECT_NEAR(welch_t_test(b, a).t, -w.t, 1e-12);
  EXPECT_NEAR(welch_t_test(b, a).p, w.p, 1e-15);
  // Undefined without spread or with one value.
  EXPECT_FALSE(welch_t_test({1, 1, 1}, {2, 2}).defined);
  EXPECT_FALSE(welch_t_test({1}, {2, 3}).defined);
}

TEST(Welch, StudentTailMatchesKnownValues) {
  // Two-sided P(|T| >= t): t = 2.228 at 10 df is the 5 % point; 1 df is Cauchy: 1 - 2 atan(t) / pi.
  EXPECT_NEAR(student_t_two_sided(2.228138851986273, 10), 0.05, 1e-9);
  EXPECT_NEAR(student_t_two_sided(1.5, 1), 1 - 2 * std::atan(1.5) / M_PI, 1e-12);
  EXPECT_NEAR(student_t_two_sided(0.0, 7), 1.0, 1e-12);
  EXPECT_NEAR(incomplete_beta(2, 3, 0.4), 0.5248, 1e-12);  // 1 - sum_{j<2} C(4,j) 0.4^j 0.6^(4-j)
}

TEST(Welch, CriticalValueInvertsTheTail) {
  EXPECT_NEAR(student_t_critical(0.05, 10), 2.228138851986273, 1e-9);
  EXPECT_NEAR(student_t_critical(0.05, 1), 12.706204736174698, 1e-7);  // Cauchy: tan(0.475 pi)
  EXPECT_NEAR(student_t_critical(1.0, 5), 0.0, 1e-9);
  EXPECT_TRUE(std::isnan(student_t_critical(0.0, 5)));
}

TEST(Holm, StepDownAdjustment) {
  // Sorted 0.005, 0.01, 0.03, 0.04 with m = 4: 0.02, 0.03, 0.06, max(0.06, 0.04) = 0.06.
  const std::vector<double> adj = holm_adjust({0.01, 0.04, 0.03, 0.005});
  ASSERT_EQ(adj.size(), 4u);
  EXPECT_NEAR(adj[0], 0.03, 1e-15);
  EXPECT_NEAR(adj[1], 0.06, 1e-15);
  EXPECT_NEAR(adj[2], 0.06, 1e-15);
  EXPECT_NEAR(adj[3], 0.02, 1e-15);
  EXPECT_EQ(holm_adjust({0.6, 0.9}), (std::vector<double>{1.0, 1.0}));
  EXPECT_TRUE(holm_adjust({}).empty());
}

TEST(Pearson, IsBoundedAndUndefinedForConstants) {
  const double x[5] = {1, 2, 3, 4, 5}, y[5] = {2, 4, 6, 8, 10}, z[5] = {5, 4, 3, 2, 1}, c[5] = {3, 3, 3, 3, 3};
  EXPECT_NEAR(pearson(x, y, 5), 1.0, 1e-15);
  EXPECT_NEAR(pearson(x, z, 5), -1.0, 1e-15);
  EXPECT_TRUE(std::isnan(pearson(x, c, 5)));
  const double w[5] = {1, 3, 2, 5, 4};
  EXPECT_NEAR(pearson(x, w, 5), 0.8, 1e-12);
}

// One run as analysis.json lists it, its test results `path` standing in for every metric.
nlohmann::json run_entry(const char* mode, int n, int seed, const std::vector<double>& path) {
  return {{"mode", mode},           {"N", n},
          {"seed", seed},           {"test_path", path},
          {"test_success", path},   {"test_path_blocked", path},
          {"test_path_free", path}, {"curve", {{{"episode", 500}, {"test_path_mean", path[0]}}}}};
}

TEST(TransferStatistics, PoolsSeedsAndTestsEveryPair) {
  nlohmann::json runs = nlohmann::json::array();
  auto add = [&](const char* mode, int seed, std::vector<double> path) {
    runs.push_back(run_entry(mode, 50, seed, path));
  };
  add("sfa", 1, {70, 72, 71});
  add("sfa", 2, {74, 73, 75});
  add("full", 1, {60, 61, 59});
  add("full", 2, {66, 64, 65});
  const nlohmann::json s = transfer_statistics(runs, {"none", "full", "sfa"}, {50});
  const nlohmann::json& cell = s["50"];
  EXPECT_FALSE(cell["modes"].contains("none"));
  EXPECT_EQ(cell["modes"]["sfa"]["seeds"], 2);
  EXPECT_EQ(cell["modes"]["sfa"]["results"], 6);
  EXPECT_NEAR(cell["modes"]["sfa"]["path_mean"].get<double>(), 72.5, 1e-12);
  ASSERT_EQ(cell["welch"].size(), 1u);  // only full vs sfa has data on both sides
  const nlohmann::json& t = cell["welch"][0];
  EXPECT_EQ(t["a"], "full");
  EXPECT_EQ(t["b"], "sfa");
  EXPECT_NEAR(t["pooled"]["p"].get<double>(), welch_t_test({60, 61, 59, 66, 64, 65}, {70, 72, 71, 74, 73, 75}).p, 1e-15);
  EXPECT_NEAR(t["seeds"]["p"].get<double>(), welch_t_test({60, 65}, {71, 74}).p, 1e-15);
  // One pair in the family: Holm leaves its p as it is; the interval brackets the difference.
  EXPECT_NEAR(t["pooled"]["p_holm"].get<double>(), t["pooled"]["p"].get<double>(), 1e-15);
  EXPECT_NEAR(t["pooled"]["diff"].get<double>(), 62.5 - 72.5, 1e-12);
  EXPECT_LT(t["pooled"]["ci"][0].get<double>(), -10.0);
  EXPECT_GT(t["pooled"]["ci"][1].get<double>(), -10.0);
  EXPECT_LT(t["pooled"]["ci"][1].get<double>(), 0.0);
}

// Each seed's mean in seed order, whatever order the runs come in (roots merged from several
// machines), as the main table prints them; a cell of one seed prints none.
TEST(TransferStatistics, ListsTheSeedMeansInSeedOrder) {
  nlohmann::json runs = nlohmann::json::array();
  auto add = [&](const char* mode, int seed, std::vector<double> path) {
    runs.push_back(run_entry(mode, 20, seed, path));
  };
  add("pca", 3, {30, 32});
  add("pca", 1, {50, 52});
  add("pca", 2, {40.96, 41.04});
  add("none", 2, {10, 11});
  const nlohmann::json s = transfer_statistics(runs, {"none", "pca"}, {20});
  const nlohmann::json& pca = s["20"]["modes"]["pca"];
  EXPECT_EQ(pca["seed_ids"], nlohmann::json::parse("[1, 2, 3]"));
  ASSERT_EQ(pca["path_seed_means"].size(), 3u);
  EXPECT_NEAR(pca["path_seed_means"][0].get<double>(), 51.0, 1e-12);
  EXPECT_NEAR(pca["path_seed_std"].get<double>(), 10.0, 1e-9);  // 51, 41, 31
  EXPECT_EQ(seed_means_text(pca), "per seed 51.0 / 41.0 / 31.0; ");
  EXPECT_EQ(seed_means_text(s["20"]["modes"]["none"]), "");
}

TEST(Plan, JobsFollowTheirDependencies) {
  ExperimentProfile p = named_profile("paper");
  p.source_model = "";  // the profile trains its own source (the default transfers from models/)
  const std::vector<Job> jobs = plan_jobs(p, "/root");
  std::map<std::string, const Job*> by_id;
  for (const Job& j : jobs) by_id[j.id] = &j;
  // 1 source + evaluation + collect + 3 fits + 6 modes x 4 N x 3 seeds x (train + evaluate) + analyze + report.
  EXPECT_EQ(jobs.size(), 6u + 6 * 4 * 3 * 2 + 2);
  std::set<std::string> before;
  for (const Job& j : jobs) {
    for (const std::string& d : j.deps) {
      EXPECT_TRUE(before.count(d)) << j.id << " runs before its dependency " << d;
      EXPECT_LT(by_id[d]->stage, j.stage);
    }
    before.insert(j.id);
  }
  EXPECT_TRUE(by_id["train-none-N20-s1"]->deps.empty());  // no transfer: starts at once
  EXPECT_EQ(by_id["train-full-N50-s2"]->deps, std::vector<std::string>{"evaluate-source"});
  EXPECT_EQ(by_id["train-sfa-N200-s3"]->deps, std::vector<std::string>{"fit-sfa"});
  EXPECT_EQ(by_id["train-controller-N50-s1"]->deps, std::vector<std::string>{"evaluate-source"});
  EXPECT_NE(command_line("/bin/slowfeat", *by_id["train-controller-N50-s1"]).find("--transfer controller --source /root/source"),
            std::string::npos);
  const std::vector<std::string>& a = by_id["analyze"]->deps;
  EXPECT_NE(std::find(a.begin(), a.end(), "evaluate-incsfa-N200-s3"), a.end());
  EXPECT_EQ(target_name("sfa", 50, 2), "sfa-N50-s2");
  // Every train job's command names its output directory and the settings file.
  const std::string line = command_line("/bin/slowfeat", *by_id["train-pca-N100-s1"]);
  EXPECT_NE(line.find("--projection /root/features/pca"), std::string::npos) << line;
  EXPECT_NE(line.find("--out /root/targets/pca-N100-s1"), std::string::npos) << line;
  EXPECT_NE(line.find("--config /root/settings/target.json"), std::string::npos) << line;
  // The ETA's priors share a unit (a training episode): the paper's evaluation of a target run
  // (4 checkpoints x 20 results x 100 configurations) is priced at a quarter of its training,
  // as measured, not at a thousandth (a first evaluation estimated the grid's train jobs at
  // 41 h each).
  EXPECT_DOUBLE_EQ(by_id["train-sfa-N50-s1"]->cost, 2000.0);
  EXPECT_DOUBLE_EQ(by_id["evaluate-sfa-N50-s1"]->cost, 500.0);
}

TEST(Plan, TheNamedProfilesTransferFromTheShippedSource) {
  for (const char* name : {"quick", "paper"}) {
    const ExperimentProfile p = named_profile(name);
    // The paper profile: the paper network; the quick one: the compact network throughout.
    const std::string shipped = std::string(name) == "paper" ? kShippedSource : kShippedCompactSource;
    EXPECT_EQ(p.source_model, shipped) << name;
    EXPECT_EQ(p.source.network, std::string(name) == "paper" ? "paper" : "compact") << name;
    EXPECT_EQ(p.target.network, p.source.network) << name;
    const std::vector<Job> jobs = plan_jobs(p, "/root");
    std::map<std::string, const Job*> by_id;
    for (const Job& j : jobs) by_id[j.id] = &j;
    EXPECT_FALSE(by_id.count("train-source") || by_id.count("evaluate-source")) << name;
    ASSERT_TRUE(by_id.count("collect") && by_id.count("train-full-N50-s1")) << name;
    EXPECT_TRUE(by_id["collect"]->deps.empty()) << name;
    EXPECT_TRUE(by_id["train-full-N50-s1"]->deps.empty()) << name;  // the source is there: starts at once
    const std::string line = command_line("/bin/slowfeat", *by_id["train-full-N50-s1"]);
    EXPECT_NE(line.find("--source " + absolute_source(shipped)), std::string::npos) << line;
  }
}

TEST(Profile, QuickAndPaperAreValidAndRefuseNonsense) {
  for (const char* name : {"quick", "paper"}) {
    ExperimentProfile p = named_profile(name);
    EXPECT_NO_THROW(validate(p, name));
    const nlohmann::json j = to_json(p);
    EXPECT_EQ(to_json(profile_from_json(j, name)), j);
  }
  EXPECT_THROW(named_profile("fast"), std::invalid_argument);
  // An unknown profile name in a run.json is reported with the file (found by fuzz_settings).
  try {
    profile_from_json(nlohmann::json{{"profile", "quibk"}}, "/root/run.json");
    ADD_FAILURE() << "accepted an unknown profile";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("/root/run.json: profile: unknown profile 'quibk'"), std::string::npos) << e.what();
  }
  ExperimentProfile p = named_profile("quick");
  p.modes = "none,magic";
  EXPECT_THROW(validate(p, "x"), std::invalid_argument);
  p = named_profile("quick");
  p.configs = "20,,x";
  EXPECT_THROW(validate(p, "x"), std::invalid_argument);
  p = named_profile("quick");
  p.source.transfer.mode = "sfa";
  EXPECT_THROW(validate(p, "x"), std::invalid_argument);
  // A text setting takes a bare number as text (grid.configs=20 is the one-element list).
  p = named_profile("quick");
  settings_of(p).apply_assignment("grid.configs=20", "--set");
  EXPECT_EQ(p.configs, "20");
  EXPECT_EQ(p.config_list(), std::vector<uint32_t>{20});
}

}  // namespace

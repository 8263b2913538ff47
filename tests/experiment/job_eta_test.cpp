// The ETA of `slowfeat run` (experiment/job_eta.h): job classes, the fallbacks from class to
// kind to every job, elapsed time, resumed jobs kept out of the samples, and the runner's
// status line using it.
#include "slowfeat/experiment/job_eta.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "slowfeat/experiment/job_runner.h"

namespace {

namespace fs = std::filesystem;
using sf::experiment::Job;
using sf::experiment::JobEta;

Job job(const std::string& id, const std::string& kind, const std::string& dir = "", double cost = 1.0) {
  Job j;
  j.id = id;
  j.kind = kind;
  j.dir = dir;
  j.cost = cost;
  return j;
}

TEST(JobEta, ClassIsTheIdWithoutItsGridCell) {
  EXPECT_EQ(sf::experiment::job_class("train-sfa-N50-s2"), "train-sfa");
  EXPECT_EQ(sf::experiment::job_class("evaluate-controller-N100-s13"), "evaluate-controller");
  EXPECT_EQ(sf::experiment::job_class("fit-pca"), "fit-pca");
  EXPECT_EQ(sf::experiment::job_class("collect"), "collect");
  EXPECT_EQ(sf::experiment::job_class("train-x-s2"), "train-x-s2");  // a seed without a cell
  EXPECT_EQ(sf::experiment::job_class("train-x-N-s2"), "train-x-N-s2");
  EXPECT_EQ(sf::experiment::job_class("-N5-s1"), "");
}

TEST(JobEta, EachJobTakesItsClassMeanElseItsCostAtItsKindsRateElseEveryJobs) {
  JobEta eta;
  const Job sfa1 = job("train-sfa-N50-s1", "train", "", 2000), sfa2 = job("train-sfa-N50-s2", "train", "", 2000);
  const Job ctl1 = job("train-controller-N50-s1", "train", "", 200);
  EXPECT_LT(eta.remaining_s({{&sfa1, 0.0}}), 0.0);  // no sample: no estimate
  eta.add_sample(sfa1, 80.0);
  eta.add_sample(sfa2, 120.0);
  eta.add_sample(ctl1, 20.0);
  // The class's mean, whatever its cost: 100 s (and the controller's 20 s).
  const Job sfa3 = job("train-sfa-N100-s3", "train", "", 5.0), ctl2 = job("train-controller-N100-s1", "train", "", 200);
  EXPECT_DOUBLE_EQ(eta.remaining_s({{&sfa3, 0.0}, {&ctl2, 0.0}}), 120.0);
  // No pca run has finished: its cost at the train jobs' rate, (80 + 120 + 20) / 4200 s per unit.
  const Job pca = job("train-pca-N50-s1", "train", "", 2100);
  EXPECT_DOUBLE_EQ(eta.remaining_s({{&pca, 0.0}}), 110.0);
  // No fit has finished: every job's rate, the same 220 / 4200 here.
  const Job fit = job("fit-sfa", "fit", "", 420);
  EXPECT_DOUBLE_EQ(eta.remaining_s({{&fit, 0.0}}), 22.0);
  // A running job counts what it has left, never less than nothing.
  EXPECT_DOUBLE_EQ(eta.remaining_s({{&sfa3, 30.0}, {&pca, 500.0}}), 70.0);
  EXPECT_DOUBLE_EQ(eta.remaining_s({}), 0.0);
}

TEST(JobEta, ResumedWorkIsRecognisedPerKind) {
  const std::string dir = ::testing::TempDir() + "slowfeat_job_eta_resumed";
  fs::remove_all(dir);
  fs::create_directories(dir + "/state");
  fs::create_directories(dir + "/evaluation");
  EXPECT_FALSE(sf::experiment::resumes_partial_work(job("train-sfa-N50-s1", "train", dir)));
  EXPECT_FALSE(sf::experiment::resumes_partial_work(job("evaluate-sfa-N50-s1", "evaluate", dir)));
  std::ofstream(dir + "/evaluation/reference-random.json") << "{}";  // a cached reference is not a checkpoint
  std::ofstream(dir + "/state/other.txt") << "x";
  EXPECT_FALSE(sf::experiment::resumes_partial_work(job("train-sfa-N50-s1", "train", dir)));
  EXPECT_FALSE(sf::experiment::resumes_partial_work(job("evaluate-sfa-N50-s1", "evaluate", dir)));
  std::ofstream(dir + "/state/resume-000100.sfb") << "x";
  std::ofstream(dir + "/evaluation/episode-000500.json") << "{}";
  EXPECT_TRUE(sf::experiment::resumes_partial_work(job("train-sfa-N50-s1", "train", dir)));
  EXPECT_TRUE(sf::experiment::resumes_partial_work(job("evaluate-sfa-N50-s1", "evaluate", dir)));
  EXPECT_FALSE(sf::experiment::resumes_partial_work(job("fit-sfa", "fit", dir)));
  EXPECT_FALSE(sf::experiment::resumes_partial_work(job("train-sfa-N50-s1", "train", "")));
}

// The runner's status lines while a second job runs after a first one finished: with the first
// a fresh job its time estimates the second's; with the first resuming a saved state there is
// no estimate yet ("ETA ?").
std::string status_after_first_job(bool first_resumes) {
  const std::string root = ::testing::TempDir() + "slowfeat_job_eta_runner_" + (first_resumes ? "r" : "f");
  fs::remove_all(root);
  fs::create_directories(root + "/first/state");
  if (first_resumes) std::ofstream(root + "/first/state/resume-000100.sfb") << "x";
  Job a = job("train-a-N5-s1", "train", root + "/first"), b = job("train-a-N5-s2", "train", root + "/second");
  a.args = {"-c", "sleep 0.2"};
  b.args = {"-c", "sleep 2"};
  b.deps = {a.id};
  sf::experiment::RunnerOptions o;
  o.program = "/bin/sh";
  o.jobs = 1;
  o.status_interval_s = 0.2;
  std::FILE* out = std::tmpfile();
  sf::experiment::run_jobs({a, b}, root, o, nullptr, out);
  std::fflush(out);
  std::rewind(out);
  std::string text;
  char buf[4096];
  for (size_t n; (n = std::fread(buf, 1, sizeof(buf), out)) > 0;) text.append(buf, n);
  std::fclose(out);
  const size_t second = text.find("1/2 jobs done, 1 running");
  return second == std::string::npos ? "no status line with the second job running:\n" + text
                                     : text.substr(second, text.find('\n', second) - second);
}

TEST(JobEta, TheRunnerLeavesResumedJobsOutOfItsEstimate) {
  const std::string fresh = status_after_first_job(false), resumed = status_after_first_job(true);
  EXPECT_EQ(fresh.find("ETA ?"), std::string::npos) << fresh;
  EXPECT_NE(fresh.find("ETA "), std::string::npos) << fresh;
  EXPECT_NE(resumed.find("ETA ?"), std::string::npos) << resumed;
}

}  // namespace

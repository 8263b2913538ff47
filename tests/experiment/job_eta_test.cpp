// The ETA of `slowfeat run` (experiment/job_eta.h): job classes, the fallbacks from class to
// kind to every job, elapsed time, a running job's own estimate, resumed jobs kept out of the
// samples, the samples kept in the markers, and the runner's status line using them.
#include "slowfeat/experiment/job_eta.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "slowfeat/experiment/job_runner.h"
#include "slowfeat/host/progress.h"

namespace {

namespace fs = std::filesystem;
using sf::experiment::Job;
using sf::experiment::JobEta;
using sf::experiment::JobLeft;

JobLeft left(const Job& j, double elapsed = 0.0, double reported = -1.0) { return {&j, elapsed, reported}; }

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
  EXPECT_LT(eta.remaining_s({left(sfa1)}), 0.0);  // no sample: no estimate
  eta.add_sample(sfa1, 80.0);
  eta.add_sample(sfa2, 120.0);
  eta.add_sample(ctl1, 20.0);
  // The class's mean, whatever its cost: 100 s (and the controller's 20 s).
  const Job sfa3 = job("train-sfa-N100-s3", "train", "", 5.0), ctl2 = job("train-controller-N100-s1", "train", "", 200);
  EXPECT_DOUBLE_EQ(eta.remaining_s({left(sfa3), left(ctl2)}), 120.0);
  // No pca run has finished: its cost at the train jobs' rate, (80 + 120 + 20) / 4200 s per unit.
  const Job pca = job("train-pca-N50-s1", "train", "", 2100);
  EXPECT_DOUBLE_EQ(eta.remaining_s({left(pca)}), 110.0);
  // No fit has finished: every job's rate, the same 220 / 4200 here.
  const Job fit = job("fit-sfa", "fit", "", 420);
  EXPECT_DOUBLE_EQ(eta.remaining_s({left(fit)}), 22.0);
  // A running job counts what it has left, never less than nothing.
  EXPECT_DOUBLE_EQ(eta.remaining_s({left(sfa3, 30.0), left(pca, 500.0)}), 70.0);
  EXPECT_DOUBLE_EQ(eta.remaining_s({}), 0.0);
  // A running job's own estimate replaces its class's, more or less than it (a resumed run).
  EXPECT_DOUBLE_EQ(eta.remaining_s({left(sfa3, 30.0, 5.0), left(pca, 0.0, 400.0)}), 405.0);
}

TEST(JobEta, AJobsOwnEstimateNeedsNoSample) {
  JobEta eta;
  const Job a = job("train-sfa-N50-s1", "train"), b = job("train-sfa-N50-s2", "train");
  EXPECT_DOUBLE_EQ(eta.remaining_s({left(a, 10.0, 90.0)}), 90.0);
  EXPECT_LT(eta.remaining_s({left(a, 10.0, 90.0), left(b)}), 0.0);  // b waits: no estimate for it
}

TEST(JobEta, DurationsAndProgressLinesParse) {
  using sf::host::format_duration;
  using sf::host::parse_duration;
  // Back to the second below an hour, to the minute above (format_duration's precision).
  for (auto [s, back] : {std::pair{0.0, 0.0}, {12.0, 12.0}, {60.0, 60.0}, {245.0, 245.0}, {3599.0, 3599.0},
                         {3600.0, 3600.0}, {3725.0, 3720.0}, {86461.0, 86460.0}})
    EXPECT_DOUBLE_EQ(parse_duration(format_duration(s)), back) << format_duration(s);
  EXPECT_DOUBLE_EQ(parse_duration("1h02m and more"), 3720.0);
  for (const char* bad : {"", "?", "m", "3", "3 m", "5m08", "2s3m", "3x"}) EXPECT_LT(parse_duration(bad), 0.0) << bad;
  using sf::host::progress_line_eta_s;
  EXPECT_DOUBLE_EQ(progress_line_eta_s("train secondary seed 3: episode 1582/2000  80 steps/s  ETA 3m08s"), 188.0);
  EXPECT_DOUBLE_EQ(progress_line_eta_s("evaluate episode 500 (checkpoint 1 of 4): result 3/20  ETA 1h02m"), 3720.0);
  EXPECT_LT(progress_line_eta_s("evaluate episode 500: result 3/20"), 0.0);
  EXPECT_LT(progress_line_eta_s("evaluate episode 500: result 1/20  ETA ?"), 0.0);
  EXPECT_LT(progress_line_eta_s("train ... ETA 5m08"), 0.0);  // cut off: not a duration
}

TEST(JobEta, MarkersKeepTheTimesOfJobsThatRanWhole) {
  using sf::experiment::job_marker_seconds;
  using sf::experiment::job_marker_text;
  EXPECT_DOUBLE_EQ(job_marker_seconds(job_marker_text(1234.5, false)), 1234.5);
  EXPECT_LT(job_marker_seconds(job_marker_text(1234.5, true)), 0.0);
  for (const char* other : {"done\n", "", "done x\n", "done -3\n", "done 12 more\n", "finished 12\n"})
    EXPECT_LT(job_marker_seconds(other), 0.0) << other;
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

// The runner's output for `jobs` (one at a time, a status line every 0.2 s).
std::string runner_output(const std::vector<Job>& jobs, const std::string& root) {
  sf::experiment::RunnerOptions o;
  o.program = "/bin/sh";
  o.jobs = 1;
  o.status_interval_s = 0.2;
  std::FILE* out = std::tmpfile();
  sf::experiment::run_jobs(jobs, root, o, nullptr, out);
  std::fflush(out);
  std::rewind(out);
  std::string text;
  char buf[4096];
  for (size_t n; (n = std::fread(buf, 1, sizeof(buf), out)) > 0;) text.append(buf, n);
  std::fclose(out);
  return text;
}

// The first (or last) status line with `head` in it ("1/2 jobs done, 1 running"), or what there was.
std::string status_line(const std::string& text, const std::string& head, bool last = false) {
  const size_t at = last ? text.rfind(head) : text.find(head);
  return at == std::string::npos ? "no status line with '" + head + "':\n" + text
                                 : text.substr(at, text.find('\n', at) - at);
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// The runner's status lines while a second job runs after a first one finished: with the first
// a fresh job its time estimates the second's; with the first resuming a saved state there is
// no estimate yet ("ETA ?"). The markers say which was which.
TEST(JobEta, TheRunnerLeavesResumedJobsOutOfItsEstimate) {
  std::string status[2], marker[2];
  for (int resumes = 0; resumes < 2; ++resumes) {
    const std::string root = ::testing::TempDir() + "slowfeat_job_eta_runner_" + (resumes ? "r" : "f");
    fs::remove_all(root);
    fs::create_directories(root + "/first/state");
    if (resumes) std::ofstream(root + "/first/state/resume-000100.sfb") << "x";
    Job a = job("train-a-N5-s1", "train", root + "/first"), b = job("train-a-N5-s2", "train", root + "/second");
    a.args = {"-c", "sleep 0.2"};
    b.args = {"-c", "sleep 2"};
    b.deps = {a.id};
    status[resumes] = status_line(runner_output({a, b}, root), "1/2 jobs done, 1 running");
    marker[resumes] = read_text(root + "/jobs/" + a.id + ".done");
  }
  EXPECT_EQ(status[0].find("ETA ?"), std::string::npos) << status[0];
  EXPECT_NE(status[0].find("ETA "), std::string::npos) << status[0];
  EXPECT_NE(status[1].find("ETA ?"), std::string::npos) << status[1];
  EXPECT_GE(sf::experiment::job_marker_seconds(marker[0]), 0.2) << marker[0];
  EXPECT_EQ(marker[1], "done\n");
}

// A plan run again: the marker of a job finished in an earlier invocation estimates its class
// from the start, and a running job that prints its own ETA is taken at its word.
TEST(JobEta, TheRunnerReadsEarlierMarkersAndTheJobsOwnEstimates) {
  const std::string root = ::testing::TempDir() + "slowfeat_job_eta_runner_again";
  fs::remove_all(root);
  fs::create_directories(root + "/jobs");
  std::ofstream(root + "/jobs/train-a-N5-s1.done") << sf::experiment::job_marker_text(600.0, false);
  Job a = job("train-a-N5-s1", "train", root + "/first"), b = job("train-a-N5-s2", "train", root + "/second");
  b.args = {"-c", "sleep 1.5"};
  // b's first status line: the marker's 600 s less the little b has run.
  const std::string with_marker = status_line(runner_output({a, b}, root), "1/2 jobs done, 1 running");
  EXPECT_NEAR(sf::host::progress_line_eta_s(with_marker), 600.0, 2.0) << with_marker;
  // Again with a third job: before it prints, the mean of both markers (b's ~1.5 s now too);
  // after, its own 7 minutes.
  Job c = job("train-a-N5-s3", "train", root + "/third");
  c.args = {"-c", "sleep 0.5; echo 'train: episode 7/9  ETA 7m00s'; sleep 1.5"};
  const std::string text = runner_output({a, b, c}, root);
  const std::string before = status_line(text, "2/3 jobs done, 1 running"),
                    own = status_line(text, "2/3 jobs done, 1 running", true);
  EXPECT_NEAR(sf::host::progress_line_eta_s(before), 300.0, 3.0) << before;
  EXPECT_NE(own.find("ETA 7m00s"), std::string::npos) << own;
}

}  // namespace

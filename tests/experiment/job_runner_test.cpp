// experiment::run_jobs, the job runner of `slowfeat run`: dependencies, failures that block
// only their dependants, markers that make a second run skip finished jobs, and a stop request
// from another thread (as the signal handler sets it) passed on to the running jobs. The jobs
// are /bin/sh command lines, so the test needs no training. Also run under ThreadSanitizer
// (preset host-tsan).
#include "slowfeat/experiment/job_runner.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace fs = std::filesystem;
using sf::experiment::Job;

std::string fresh_root(const std::string& name) {
  const std::string root = ::testing::TempDir() + "slowfeat_job_runner_" + name;
  fs::remove_all(root);
  fs::create_directories(root);
  return root;
}

Job shell_job(const std::string& id, const std::string& script, std::vector<std::string> deps = {}) {
  Job j;
  j.id = id;
  j.kind = "train";
  j.args = {"-c", script};
  j.deps = std::move(deps);
  return j;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

sf::experiment::RunnerOptions shell_runner() {
  sf::experiment::RunnerOptions o;
  o.program = "/bin/sh";
  o.jobs = 2;
  o.status_interval_s = 3600;
  return o;
}

TEST(JobRunner, DependenciesFailuresAndMarkers) {
  const std::string root = fresh_root("deps");
  // a -> (b, c) -> d; e fails, f depends on e. Each job appends its id to order.txt when it runs.
  const std::string order = root + "/order.txt";
  auto step = [&](const std::string& id) { return "echo " + id + " >> " + order + "; echo progress of " + id; };
  const std::vector<Job> jobs = {shell_job("a", step("a")), shell_job("b", step("b"), {"a"}),
                                 shell_job("c", step("c"), {"a"}), shell_job("d", step("d"), {"b", "c"}),
                                 shell_job("e", step("e") + "; exit 3"), shell_job("f", step("f"), {"e"})};
  std::FILE* out = std::tmpfile();
  ASSERT_NE(out, nullptr);
  const sf::experiment::RunnerResult r = sf::experiment::run_jobs(jobs, root, shell_runner(), nullptr, out);
  std::fclose(out);
  EXPECT_EQ(r.done, 4u);
  EXPECT_EQ(r.failed, 1u);
  EXPECT_EQ(r.blocked, 1u);
  EXPECT_FALSE(r.interrupted);
  ASSERT_EQ(r.failures.size(), 1u);
  EXPECT_NE(r.failures[0].find("e: exit status 3"), std::string::npos) << r.failures[0];
  const std::string ran = slurp(order);
  EXPECT_EQ(ran.find('f'), std::string::npos) << ran;
  EXPECT_LT(ran.find('a'), ran.find('b'));
  EXPECT_LT(ran.find('a'), ran.find('c'));
  EXPECT_LT(ran.find('b'), ran.find('d'));
  EXPECT_LT(ran.find('c'), ran.find('d'));
  for (const char* id : {"a", "b", "c", "d"}) EXPECT_TRUE(fs::exists(root + "/jobs/" + id + ".done")) << id;
  EXPECT_FALSE(fs::exists(root + "/jobs/e.done"));
  EXPECT_NE(slurp(root + "/logs/d.log").find("progress of d"), std::string::npos);

  // Again: the four finished jobs are skipped, e fails again, f stays blocked.
  fs::remove(order);
  const sf::experiment::RunnerResult again = sf::experiment::run_jobs(jobs, root, shell_runner(), nullptr, std::tmpfile());
  EXPECT_EQ(again.skipped_done, 4u);
  EXPECT_EQ(again.done, 0u);
  EXPECT_EQ(again.failed, 1u);
  EXPECT_EQ(slurp(order), "e\n");
}

TEST(JobRunner, AStopRequestFromAnotherThreadStopsTheRunningJobs) {
  const std::string root = fresh_root("stop");
  // Two long jobs that exit 130 on SIGINT (as slowfeat train does after saving), and one that
  // depends on them and must not start.
  const std::string wait_for_int = "trap 'exit 130' INT; sleep 60 & wait $!";
  const std::vector<Job> jobs = {shell_job("long1", wait_for_int), shell_job("long2", wait_for_int),
                                 shell_job("after", "true", {"long1", "long2"})};
  std::atomic<int> stop{0};
  std::thread requester([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(700));
    stop.store(2);  // what the SIGINT handler stores
  });
  const auto t0 = std::chrono::steady_clock::now();
  const sf::experiment::RunnerResult r = sf::experiment::run_jobs(jobs, root, shell_runner(), &stop, std::tmpfile());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  requester.join();
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(r.done, 0u);
  EXPECT_EQ(r.failed, 0u) << (r.failures.empty() ? "" : r.failures[0]);  // exit 130 after a stop is not a failure
  EXPECT_LT(seconds, 20.0);
  EXPECT_FALSE(fs::exists(root + "/jobs/after.done"));
}

}  // namespace

#include "slowfeat/experiment/job_runner.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <thread>

#include "slowfeat/experiment/job_eta.h"
#include "slowfeat/host/files.h"

namespace sf {
namespace experiment {
namespace {

using Clock = std::chrono::steady_clock;

struct Running {
  const Job* job;
  pid_t pid;
  Clock::time_point started;
  bool resumed;  // continues an earlier invocation's work: not a sample for the ETA
};

// The last non-empty line of a job's log (its latest progress line).
std::string last_line(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return "";
  const std::streamoff size = in.tellg();
  const std::streamoff from = size > 4096 ? size - 4096 : 0;
  in.seekg(from);
  std::string tail((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  while (!tail.empty() && (tail.back() == '\n' || tail.back() == '\r')) tail.pop_back();
  const size_t cut = tail.find_last_of("\r\n");
  return cut == std::string::npos ? tail : tail.substr(cut + 1);
}

pid_t spawn(const std::string& program, const Job& job, const std::string& log) {
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  // Child: output to the job's log, its own process group (a terminal's Ctrl-C reaches the
  // runner only, which then asks each job to stop), and killed with the runner if the runner
  // dies without asking (SIGKILL): no orphan keeps a run directory locked; the job resumes
  // from its checkpoint when the plan runs again.
  ::setpgid(0, 0);
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (::getppid() != parent) ::_exit(1);
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd >= 0) {
    ::dup2(fd, 1);
    ::dup2(fd, 2);
  }
  ::setenv("SLOWFEAT_PROGRESS_INTERVAL", "5", 1);
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(program.c_str()));
  for (const std::string& a : job.args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  ::execv(program.c_str(), argv.data());
  std::fprintf(stderr, "cannot execute %s: %s\n", program.c_str(), std::strerror(errno));
  ::_exit(127);
}

}  // namespace

RunnerResult run_jobs(const std::vector<Job>& jobs, const std::string& root, const RunnerOptions& o,
                      const std::atomic<int>* stop, std::FILE* out) {
  RunnerResult result;
  host::make_directories(root + "/jobs");
  host::make_directories(root + "/logs");
  auto marker = [&](const Job& j) { return root + "/jobs/" + j.id + ".done"; };
  std::set<std::string> done, failed;
  for (const Job& j : jobs) {
    // Finished: its marker, or every result file it names (a root kept without markers).
    const bool results_present =
        !j.results.empty() && std::all_of(j.results.begin(), j.results.end(),
                                          [](const std::string& f) { return std::filesystem::exists(f); });
    if (std::filesystem::exists(marker(j)) || results_present) {
      done.insert(j.id);
      ++result.skipped_done;
    }
  }
  std::vector<Running> running;
  std::set<std::string> started;
  JobEta timing;
  host::ProgressLine status(out, o.status_interval_s);
  // The samples of earlier invocations on this root: their markers' times.
  for (const Job& j : jobs) {
    if (!done.count(j.id)) continue;
    std::ifstream m(marker(j));
    const std::string text((std::istreambuf_iterator<char>(m)), std::istreambuf_iterator<char>());
    const double s = job_marker_seconds(text);
    if (s >= 0.0) timing.add_sample(j, s);
  }
  auto eta = [&]() -> std::string {
    std::vector<JobLeft> left;
    for (const Job& j : jobs) {
      if (done.count(j.id) || failed.count(j.id)) continue;
      JobLeft l;
      l.job = &j;
      for (const Running& r : running)
        if (r.job == &j) {
          l.elapsed_s = std::chrono::duration<double>(Clock::now() - r.started).count();
          l.reported_left_s = host::progress_line_eta_s(last_line(root + "/logs/" + j.id + ".log"));
        }
      left.push_back(l);
    }
    const double s = timing.remaining_s(left);
    return s < 0.0 ? "?" : host::format_duration(s / std::max(1u, o.jobs));
  };
  bool stopping = false;
  auto draw = [&](bool force) {
    char head[200];
    std::snprintf(head, sizeof(head), "run: %zu/%zu jobs done, %zu running, %u failed, ETA %s", done.size(),
                  jobs.size(), running.size(), result.failed, eta().c_str());
    std::string text = head;
    for (const Running& r : running) {
      const double s = std::chrono::duration<double>(Clock::now() - r.started).count();
      std::string line = last_line(root + "/logs/" + r.job->id + ".log");
      if (line.size() > 150) line = line.substr(0, 150);
      text += "\n  " + r.job->id + " (" + host::format_duration(s) + "): " + line;
    }
    status.update_block(text, force);
  };
  for (;;) {
    if (!stopping && stop && stop->load()) {
      stopping = true;
      result.interrupted = true;
      for (const Running& r : running) ::kill(r.pid, SIGINT);  // each job saves and exits
    }
    // Start what is ready.
    while (!stopping && running.size() < o.jobs) {
      const Job* next = nullptr;
      for (const Job& j : jobs) {
        if (done.count(j.id) || failed.count(j.id) || started.count(j.id)) continue;
        bool ready = true, impossible = false;
        for (const std::string& d : j.deps) {
          ready = ready && done.count(d);
          impossible = impossible || failed.count(d);
        }
        if (impossible) {
          failed.insert(j.id);
          ++result.blocked;
          status.message("run: skipping " + j.id + ": a job it depends on failed");
          continue;
        }
        if (ready) {
          next = &j;
          break;
        }
      }
      if (!next) break;
      started.insert(next->id);
      const std::string log = root + "/logs/" + next->id + ".log";
      const bool resumed = resumes_partial_work(*next);
      running.push_back({next, spawn(o.program, *next, log), Clock::now(), resumed});
      status.message("run: started " + next->id + " (log: " + log + ")");
    }
    if (running.empty()) break;
    draw(false);
    // Reap finished jobs.
    int st = 0;
    const pid_t pid = ::waitpid(-1, &st, WNOHANG);
    if (pid <= 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
      continue;
    }
    for (size_t i = 0; i < running.size(); ++i) {
      if (running[i].pid != pid) continue;
      const Job& j = *running[i].job;
      const double secs = std::chrono::duration<double>(Clock::now() - running[i].started).count();
      const bool ok = WIFEXITED(st) && WEXITSTATUS(st) == 0;
      if (ok) {
        host::write_text_atomic(marker(j), job_marker_text(secs, running[i].resumed));
        done.insert(j.id);
        if (!running[i].resumed) timing.add_sample(j, secs);
        ++result.done;
        status.message("run: finished " + j.id + " in " + host::format_duration(secs));
      } else if (!(stopping && WIFEXITED(st) && (WEXITSTATUS(st) == 130 || WEXITSTATUS(st) == 143))) {
        failed.insert(j.id);
        ++result.failed;
        const std::string why = WIFEXITED(st) ? "exit status " + std::to_string(WEXITSTATUS(st))
                                              : "signal " + std::to_string(WTERMSIG(st));
        // The job's last words (its "slowfeat: error: ..." line) name the cause in the summary.
        const std::string log = root + "/logs/" + j.id + ".log";
        const std::string last = last_line(log);
        const std::string f = j.id + ": " + why + (last.empty() ? "" : ": " + last) + " (log: " + log + ")";
        result.failures.push_back(f);
        status.message("run: FAILED " + f);
      }
      running.erase(running.begin() + static_cast<long>(i));
      break;
    }
  }
  draw(true);
  status.finish();
  return result;
}

}  // namespace experiment
}  // namespace sf

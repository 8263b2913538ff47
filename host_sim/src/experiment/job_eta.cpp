#include "slowfeat/experiment/job_eta.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <system_error>

namespace fs = std::filesystem;

namespace sf {
namespace experiment {

namespace {

// Length of s[0, end) without a trailing "-<letter><digits>" (npos when there is none).
size_t strip_tag(const std::string& s, size_t end, char letter) {
  size_t i = end;
  while (i > 0 && std::isdigit(static_cast<unsigned char>(s[i - 1]))) --i;
  if (i == end || i < 2 || s[i - 1] != letter || s[i - 2] != '-') return std::string::npos;
  return i - 2;
}

bool has_file_starting(const fs::path& dir, const char* prefix) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return false;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
    if (it->path().filename().string().rfind(prefix, 0) == 0) return true;
  return false;
}

}  // namespace

std::string job_class(const std::string& id) {
  const size_t seed = strip_tag(id, id.size(), 's');
  const size_t cell = seed == std::string::npos ? seed : strip_tag(id, seed, 'N');
  return cell == std::string::npos ? id : id.substr(0, cell);
}

bool resumes_partial_work(const Job& job) {
  if (job.dir.empty()) return false;
  if (job.kind == "train") return has_file_starting(fs::path(job.dir) / "state", "resume-");
  if (job.kind == "evaluate") return has_file_starting(fs::path(job.dir) / "evaluation", "episode-");
  return false;
}

void JobEta::add_sample(const Job& job, double seconds) {
  by_class_[job_class(job.id)].add(seconds, job.cost);
  by_kind_[job.kind].add(seconds, job.cost);
  all_.add(seconds, job.cost);
}

std::string job_marker_text(double seconds, bool resumed) {
  if (resumed) return "done\n";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "done %.1f\n", seconds);
  return buf;
}

double job_marker_seconds(const std::string& text) {
  double s = -1.0;
  char end = 0;
  // "done <seconds>" and nothing after but the newline.
  if (std::sscanf(text.c_str(), "done %lf%c", &s, &end) < 1 || (end != 0 && end != '\n') || !(s >= 0.0)) return -1.0;
  return s;
}

double JobEta::remaining_s(const std::vector<JobLeft>& left) const {
  double total = 0.0;
  for (const JobLeft& l : left) {
    if (l.reported_left_s >= 0.0) {
      total += l.reported_left_s;
      continue;
    }
    if (all_.n == 0) return -1.0;
    const Job* job = l.job;
    const double elapsed = l.elapsed_s;
    const auto c = by_class_.find(job_class(job->id));
    const auto k = by_kind_.find(job->kind);
    const Mean& per_cost = k != by_kind_.end() ? k->second : all_;
    const double expected = c != by_class_.end() ? c->second.seconds / c->second.n
                            : per_cost.cost > 0.0 ? per_cost.seconds / per_cost.cost * job->cost
                                                  : per_cost.seconds / per_cost.n;
    total += std::max(0.0, expected - elapsed);
  }
  return total;
}

}  // namespace experiment
}  // namespace sf

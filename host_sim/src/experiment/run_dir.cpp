#include "slowfeat/experiment/run_dir.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <stdexcept>

#include "slowfeat/experiment/settings.h"
#include "slowfeat/host/files.h"
#include "slowfeat/nn/precision.h"
#include "slowfeat_git.h"
#include "slowfeat_version.h"

namespace fs = std::filesystem;

namespace sf {
namespace experiment {
namespace {

constexpr const char* kManifestFormat = "slowfeat.run";
constexpr int kManifestVersion = 1;

std::string utc_now() {
  char buf[32];
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace

RunDir::RunDir(std::string path) : path_(std::move(path)) {
  while (path_.size() > 1 && path_.back() == '/') path_.pop_back();
}

RunDir::~RunDir() {
  if (lock_fd_ >= 0) ::close(lock_fd_);
}

bool RunDir::exists(const std::string& relative) const {
  std::error_code ec;
  return fs::exists(file(relative), ec);
}

void RunDir::refuse_if_foreign() const {
  std::error_code ec;
  if (!fs::is_directory(path_, ec) || has_manifest()) return;
  for (const fs::directory_entry& e : fs::directory_iterator(path_, ec)) {
    const std::string name = e.path().filename().string();
    if (name != ".lock" && !host::is_atomic_write_leftover(name))
      throw std::runtime_error(path_ + " exists, is not empty and holds no run.json: refusing to write into it");
  }
}

void RunDir::create_and_lock() {
  std::error_code ec;
  if (fs::exists(path_, ec) && !fs::is_directory(path_, ec))
    throw std::runtime_error(path_ + ": exists and is not a directory");
  host::make_directories(path_);
  const std::string lock = file(".lock");
  lock_fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd_ < 0) throw std::runtime_error("cannot write in '" + path_ + "': " + host::errno_text(errno));
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    char pid[32] = {};
    (void)!::pread(lock_fd_, pid, sizeof(pid) - 1, 0);
    ::close(lock_fd_);
    lock_fd_ = -1;
    throw std::runtime_error(path_ + ": another slowfeat process (pid " + std::string(pid) +
                             ") is working in this run directory");
  }
  const std::string me = std::to_string(::getpid());
  if (::ftruncate(lock_fd_, 0) == 0) (void)!::pwrite(lock_fd_, me.data(), me.size(), 0);
}

nlohmann::json read_json_file(const std::string& path) {
  const std::vector<uint8_t> bytes = host::read_file(path);
  nlohmann::json j = nlohmann::json::parse(bytes.begin(), bytes.end(), nullptr, false);
  if (j.is_discarded()) throw std::runtime_error(path + ": not valid JSON");
  return j;
}

nlohmann::json RunDir::read_manifest() const {
  const std::string p = file("run.json");
  const nlohmann::json j = read_json_file(p);
  if (!j.is_object()) throw std::runtime_error(p + ": not a JSON object");
  if (j.value("format", "") != kManifestFormat || j.value("version", 0) != kManifestVersion)
    throw std::runtime_error(p + ": not a slowfeat run manifest (format " + kManifestFormat + " version " +
                             std::to_string(kManifestVersion) + ")");
  if (!j.contains("config") || !j["config"].is_object()) throw std::runtime_error(p + ": no \"config\" object");
  return j;
}

void RunDir::write_manifest(const std::string& stage, const nlohmann::json& config,
                            const nlohmann::json& extra) const {
  nlohmann::json j = extra.is_object() ? extra : nlohmann::json::object();
  j["format"] = kManifestFormat;
  j["version"] = kManifestVersion;
  j["stage"] = stage;
  j["config"] = config;
  j["git_revision"] = SLOWFEAT_GIT_REVISION;
  j["slowfeat_version"] = SLOWFEAT_VERSION;
  j["float_kernels"] = nn::float_kernels_isa();  // what the run's float arithmetic ran on
  j["created_utc"] = utc_now();
  host::write_text_atomic(file("run.json"), j.dump(2) + "\n");
}

void RunDir::check_same_job(const std::string& stage, const nlohmann::json& identity,
                            const nlohmann::json& stored_identity) const {
  const nlohmann::json m = read_manifest();
  const std::string stored_stage = m.value("stage", "");
  if (stored_stage != stage)
    throw std::runtime_error(path_ + " holds a '" + stored_stage + "' job, not '" + stage +
                             "': choose a new directory");
  const std::vector<std::string> diff = differing_keys(stored_identity, identity);
  if (diff.empty()) return;
  std::string msg = path_ + " holds a run with another configuration (" + std::to_string(diff.size()) +
                    " differing key" + (diff.size() == 1 ? "" : "s") + ", stored -> requested):";
  for (const std::string& d : diff) msg += "\n  " + d;
  msg += "\nrefusing to overwrite it: choose a new --out directory, or repeat the stored settings to resume";
  throw std::runtime_error(msg);
}

std::vector<CheckpointFile> RunDir::list(const std::string& sub, const std::string& prefix) const {
  std::vector<CheckpointFile> out;
  std::error_code ec;
  const fs::path dir = file(sub);
  if (!fs::is_directory(dir, ec)) return out;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    unsigned episode = 0;
    char tail[8] = {};
    if (name.size() == prefix.size() + 10 && name.compare(0, prefix.size(), prefix) == 0 &&
        std::sscanf(name.c_str() + prefix.size(), "%6u%4s", &episode, tail) == 2 && std::strcmp(tail, ".sfb") == 0)
      out.push_back({episode, e.path().string()});
  }
  std::sort(out.begin(), out.end(), [](const CheckpointFile& a, const CheckpointFile& b) { return a.episode < b.episode; });
  return out;
}

std::vector<CheckpointFile> RunDir::checkpoints() const { return list("checkpoints", "episode-"); }
std::vector<CheckpointFile> RunDir::resume_states() const { return list("state", "resume-"); }

std::string RunDir::checkpoint_name(uint32_t episode) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "checkpoints/episode-%06u.sfb", episode);
  return buf;
}

std::string RunDir::evaluation_name(uint32_t episode) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "evaluation/episode-%06u.json", episode);
  return buf;
}

std::string RunDir::resume_name(uint32_t episode) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "state/resume-%06u.sfb", episode);
  return buf;
}

void RunDir::remove_temporaries() const {
  std::error_code ec;
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(path_, ec)) {
    if (e.path().filename().string().find(".tmp-") != std::string::npos) fs::remove(e.path(), ec);
  }
}

}  // namespace experiment
}  // namespace sf

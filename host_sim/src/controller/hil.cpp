#include "slowfeat/controller/hil.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

#include "slowfeat/controller/controller_run.h"
#include "slowfeat/core/fpu.h"
#include "slowfeat/host/files.h"
#include "slowfeat/host/npy.h"
#include "slowfeat/rl/hil_wire.h"
#include "slowfeat/sim/config_sampler.h"

extern char** environ;

namespace fs = std::filesystem;

namespace sf {
namespace experiment {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kMhz = 600.0;  // the M7 clock the control rate is quoted at

std::string hex(uint64_t v) {
  char b[32];
  std::snprintf(b, sizeof(b), "0x%llx", static_cast<unsigned long long>(v));
  return b;
}

// Address of a symbol of the image (arm-none-eabi-nm), for the plugin's mark hooks.
uint64_t symbol_address(const std::string& nm, const std::string& image, const std::string& name) {
  const std::string cmd = "'" + nm + "' '" + image + "' 2>/dev/null";
  std::FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) throw std::runtime_error("cannot run " + nm);
  char line[512];
  uint64_t addr = 0;
  bool found = false;
  while (std::fgets(line, sizeof(line), p)) {
    char a[64], t[8], n[400];
    if (std::sscanf(line, "%63s %7s %399s", a, t, n) == 3 && name == n) {
      addr = std::strtoull(a, nullptr, 16);
      found = true;
    }
  }
  const int status = ::pclose(p);
  if (status != 0) throw std::runtime_error(nm + " failed on '" + image + "' (is it an ARM ELF image?)");
  if (!found)
    throw std::runtime_error("'" + image + "' has no symbol " + name +
                             " (not a slowfeat board image?); --no-icount runs without counting");
  return addr;
}

// The QEMU process and the two pipes, with timeouts that notice a dead emulator.
class Board {
 public:
  Board(const HilOptions& o, const std::string& pipe_dir, const std::string& log_path, const std::string& counts_path)
      : timeout_s_(o.timeout_s), log_path_(log_path) {
    to_board_ = pipe_dir + "/to_board";
    from_board_ = pipe_dir + "/from_board";
    for (const std::string& p : {to_board_, from_board_}) {
      ::unlink(p.c_str());
      if (::mkfifo(p.c_str(), 0600) != 0) throw std::runtime_error("cannot create the pipe '" + p + "': " + std::strerror(errno));
    }
    std::vector<std::string> args = {o.qemu, "-M", "mps2-an500", "-nographic", "-monitor", "none", "-serial", "null"};
    std::string semi = "enable=on,target=native,arg=hil,arg=" + to_board_ + ",arg=" + from_board_;
    if (to_board_.find(',') != std::string::npos)
      throw std::runtime_error("--out: the path '" + pipe_dir + "' contains a ',' (QEMU's option separator)");
    if (!o.plugin.empty()) semi += ",arg=--icount";
    args.insert(args.end(), {"-semihosting-config", semi, "-kernel", o.image});
    if (!o.plugin.empty()) {
      const uint64_t mark = symbol_address(o.nm, o.image, "sf_icount_mark");
      const uint64_t resume = symbol_address(o.nm, o.image, "sf_icount_resume");
      args.insert(args.end(), {"-plugin", o.plugin + ",mark=" + hex(mark) + ",resume=" + hex(resume) + ",out=" + counts_path});
    }
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 1, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const int rc = ::posix_spawnp(&pid_, o.qemu.c_str(), &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) throw std::runtime_error("cannot start " + o.qemu + ": " + std::strerror(rc));
    // The pipe to the board first (the image opens it first), then the one back.
    const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s_);
    for (;;) {
      out_ = ::open(to_board_.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC);
      if (out_ >= 0) break;
      if (errno != ENXIO) throw std::runtime_error("cannot open '" + to_board_ + "': " + std::strerror(errno));
      check_alive("before it opened its input");
      if (Clock::now() > deadline) fail("the board did not open its input within the timeout");
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ::fcntl(out_, F_SETFL, ::fcntl(out_, F_GETFL) & ~O_NONBLOCK);
    in_ = ::open(from_board_.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (in_ < 0) throw std::runtime_error("cannot open '" + from_board_ + "': " + std::strerror(errno));
  }
  ~Board() {
    if (out_ >= 0) ::close(out_);
    if (in_ >= 0) ::close(in_);
    if (pid_ > 0 && !exited_) {
      ::kill(pid_, SIGTERM);
      int st;
      ::waitpid(pid_, &st, 0);
    }
    ::unlink(to_board_.c_str());
    ::unlink(from_board_.c_str());
  }

  void send(const uint8_t* p, size_t n) {
    while (n) {
      const ssize_t w = ::write(out_, p, n);
      if (w < 0) {
        if (errno == EINTR) continue;
        if (errno == EPIPE) check_alive("while it was being sent a message");
        throw std::runtime_error(std::string("writing to the board: ") + std::strerror(errno));
      }
      p += w;
      n -= static_cast<size_t>(w);
    }
  }
  void receive(uint8_t* p, size_t n, const char* what) {
    const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s_);
    while (n) {
      pollfd pf{in_, POLLIN, 0};
      const int r = ::poll(&pf, 1, 50);
      if (r < 0 && errno != EINTR) throw std::runtime_error(std::string("poll: ") + std::strerror(errno));
      if (r > 0) {
        const ssize_t got = ::read(in_, p, n);
        if (got > 0) {
          p += got;
          n -= static_cast<size_t>(got);
          continue;
        }
        if (got == 0 && (pf.revents & POLLHUP)) {
          wait_exit(5.0);
          fail(std::string("the board closed its output while the host waited for ") + what);
        }
      }
      check_alive(what);
      if (Clock::now() > deadline) fail(std::string("no answer from the board within ") + std::to_string(timeout_s_) + " s (" + what + ")");
    }
  }
  // Waits for QEMU to exit; returns its status (-1 on a timeout).
  int wait_exit(double seconds) {
    const auto deadline = Clock::now() + std::chrono::duration<double>(seconds);
    while (!exited_) {
      int st = 0;
      const pid_t r = ::waitpid(pid_, &st, WNOHANG);
      if (r == pid_) {
        exited_ = true;
        status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
        break;
      }
      if (Clock::now() > deadline) return -1;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return status_;
  }
  [[noreturn]] void fail(const std::string& why) {
    std::ifstream in(log_path_);
    std::stringstream ss;
    ss << in.rdbuf();
    std::string lines;
    std::istringstream is(ss.str());
    for (std::string l; std::getline(is, l);)
      if (l.rfind("@@mark ", 0) != 0) lines += "\n  " + l;
    if (lines.size() > 2000) lines = "\n  ..." + lines.substr(lines.size() - 2000);
    throw std::runtime_error("hil: " + why + (exited_ ? " (QEMU exited with status " + std::to_string(status_) + ")" : "") +
                             "; QEMU's output (" + log_path_ + "):" + (lines.empty() ? " none" : lines));
  }

 private:
  void check_alive(const std::string& what) {
    if (exited_) fail("QEMU is not running (" + what + ")");
    int st = 0;
    if (::waitpid(pid_, &st, WNOHANG) == pid_) {
      exited_ = true;
      status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      fail("QEMU exited " + what);
    }
  }

  double timeout_s_;
  std::string log_path_, to_board_, from_board_;
  pid_t pid_ = -1;
  int out_ = -1, in_ = -1;
  bool exited_ = false;
  int status_ = 0;
};

// After an 'E' tag: the board's message, then it exits; throws with it.
[[noreturn]] void board_error(Board& board, const std::string& context) {
  uint8_t len[4];
  board.receive(len, 4, "an error message");
  std::string text(std::min<uint32_t>(rl::get_u32(len), 1000), '\0');
  board.receive(reinterpret_cast<uint8_t*>(text.data()), text.size(), "an error message");
  board.wait_exit(5.0);
  board.fail(context + text);
}

// The board as a ControllerStepper, checked against the host's agent at every step.
class CheckedBoard final : public ControllerStepper {
 public:
  CheckedBoard(Board& b, rl::SlowFeatureAgent& host, size_t frame_bytes)
      : board_(b), host_(host), msg_(rl::kHilStepHeaderBytes + frame_bytes), frame_bytes_(frame_bytes) {}
  uint32_t begin(const uint8_t* frame) override {
    msg_[0] = rl::kHilBegin;
    std::memcpy(msg_.data() + 1, frame, frame_bytes_);
    board_.send(msg_.data(), 1 + frame_bytes_);
    bool trained = false;
    const uint32_t a = answer(&trained);
    uint32_t h = 0;
    check_host(host_.begin_episode(frame, &h));
    compare(a, h, trained, false);
    step_in_episode_ = 0;
    return a;
  }
  uint32_t step(float reward, const uint8_t* frame, bool terminated, bool episode_end, bool* trained) override {
    msg_[0] = rl::kHilStep;
    uint32_t bits;
    std::memcpy(&bits, &reward, 4);
    rl::put_u32(msg_.data() + 1, bits);
    msg_[5] = terminated ? 1 : 0;
    msg_[6] = episode_end ? 1 : 0;
    std::memcpy(msg_.data() + rl::kHilStepHeaderBytes, frame, frame_bytes_);
    board_.send(msg_.data(), msg_.size());
    bool board_trained = false;
    const uint32_t a = answer(&board_trained);
    uint32_t h = 0;
    bool host_trained = false;
    check_host(host_.step(reward, frame, terminated, episode_end, &h, &host_trained));
    ++step_in_episode_;
    compare(episode_end ? 0 : a, episode_end ? 0 : h, board_trained, host_trained);
    if (trained) *trained = board_trained;
    trained_.push_back(board_trained ? 1 : 0);
    return a;
  }
  void set_episode(uint32_t e) { episode_ = e; }
  const std::string& divergence() const { return divergence_; }
  const std::vector<uint8_t>& trained_flags() const { return trained_; }

 private:
  uint32_t answer(bool* trained) {
    uint8_t tag = 0;
    board_.receive(&tag, 1, "an action");
    if (tag == rl::kHilError) board_error(board_, "the board reported: ");
    if (tag != rl::kHilAction) board_.fail("unexpected message tag " + std::to_string(tag) + " instead of an action");
    uint8_t m[2];
    board_.receive(m, 2, "an action");
    *trained = m[1] != 0;
    if (m[0] >= sim::kNumActions) board_.fail("the board answered action " + std::to_string(m[0]));
    return m[0];
  }
  void check_host(const Status& s) {
    if (!s.is_ok()) throw std::runtime_error(std::string("hil: the host's agent: ") + s.message());
  }
  void compare(uint32_t board, uint32_t host, bool board_trained, bool host_trained) {
    if (!divergence_.empty() || (board == host && board_trained == host_trained)) return;
    divergence_ = "episode " + std::to_string(episode_ + 1) + ", step " + std::to_string(step_in_episode_) +
                  ": the board " + (board == host ? "trained " + std::to_string(board_trained) + ", the host " +
                                                        std::to_string(host_trained)
                                                  : "chose action " + std::to_string(board) + ", the host " +
                                                        std::to_string(host));
  }

  Board& board_;
  rl::SlowFeatureAgent& host_;
  std::vector<uint8_t> msg_;
  size_t frame_bytes_;
  uint32_t episode_ = 0, step_in_episode_ = 0;
  std::string divergence_;
  std::vector<uint8_t> trained_;
};

struct Stats {
  double mean = 0, max = 0, min = 0;
  uint64_t n = 0;
};
Stats stats_of(const std::vector<uint64_t>& v) {
  Stats s;
  s.n = v.size();
  if (v.empty()) return s;
  s.min = s.max = static_cast<double>(v[0]);
  double sum = 0;
  for (uint64_t x : v) {
    sum += static_cast<double>(x);
    s.min = std::min(s.min, static_cast<double>(x));
    s.max = std::max(s.max, static_cast<double>(x));
  }
  s.mean = sum / static_cast<double>(v.size());
  return s;
}
nlohmann::json json_of(const Stats& s) {
  return {{"n", s.n}, {"mean", s.mean}, {"min", s.min}, {"max", s.max}, {"mean_ms_at_600mhz", s.mean / kMhz / 1e3},
          {"max_ms_at_600mhz", s.max / kMhz / 1e3}};
}

}  // namespace

HilOutcome run_hil(const HilOptions& o_in, host::ProgressLine* progress) {
  const auto started = Clock::now();
  HilOptions o = o_in;
  TrainConfig& config = o.config;
  config.transfer.mode = "controller";
  validate(config, "settings");
  config.transfer = absolute_paths(config.transfer);
  std::error_code ec;
  if (!fs::is_regular_file(o.image, ec)) throw std::runtime_error("--image '" + o.image + "': no such file");
  if (o.icount && o.plugin.empty()) {
    const std::string next = (fs::path(o.image).parent_path() / "icount_plugin.so").string();
    if (fs::exists(next, ec)) o.plugin = next;
  }
  if (o.icount && !o.plugin.empty() && !fs::is_regular_file(o.plugin, ec))
    throw std::runtime_error("--plugin '" + o.plugin + "': no such file");
  if (!o.icount) o.plugin.clear();
  host::make_directories(o.out);
  const std::string out = fs::absolute(o.out).string();

  // The backbone exactly as `slowfeat train --transfer controller` resolves it.
  const ControllerBackbone resolved = resolve_controller_backbone(config, out + "/backbone.sfb");
  write_backbone(resolved);
  const TransferInputs& inputs = resolved.inputs;
  const deploy::QuantPolicyHost& backbone = resolved.policy;
  const quant::QuantPolicy& bp = backbone.policy();
  const rl::SlowFeatureLearnerConfig lc = controller_learner_config(config, bp.net.shape.hidden, bp.net.fc1.output);
  const uint32_t backbone_id = inputs.backbone_id;  // host::content_id, as the export's kBlobId

  enable_flush_to_zero();
  HostControllerAgent host_agent(bp, lc, config.seed);
  const std::string log_path = out + "/qemu.log", counts_path = out + "/icount.txt";
  ::unlink(counts_path.c_str());
  Board board(o, out, log_path, counts_path);

  // Configuration and generators (the same as the host agent's).
  ControllerGenerators g = controller_generators(config.seed);
  const Pcg32State states[3] = {g.init.state(), g.replay.state(), g.act.state()};
  std::vector<uint8_t> msg(rl::kHilConfigBytes);
  rl::encode_hil_config(lc, states, msg.data());
  board.send(msg.data(), msg.size());
  uint8_t tag = 0;
  board.receive(&tag, 1, "the board's ready message");
  if (tag == rl::kHilError) board_error(board, "the board refused the configuration: ");
  if (tag != rl::kHilReady) board.fail("the board answered tag " + std::to_string(tag) + " instead of ready");
  uint8_t ready[16];
  board.receive(ready, sizeof(ready), "the board's ready message");
  const uint32_t board_id = rl::get_u32(ready), board_d = rl::get_u32(ready + 4);
  const uint32_t board_arena_used = rl::get_u32(ready + 8), board_arena = rl::get_u32(ready + 12);
  if (board_id != backbone_id || board_d != lc.state_dim) {
    char m[256];
    std::snprintf(m, sizeof(m), "the image runs another backbone (model id %08x, %u hidden units) than --source (%s: id %08x, %u)",
                  board_id, board_d, inputs.backbone.c_str(), backbone_id, lc.state_dim);
    board.fail(m);
  }

  const sim::ConfigSets sets = config_sets_of(config, nullptr);
  const TrainingEpisodes episodes(config.task_enum(), config.seed, &sets);
  CheckedBoard stepper(board, host_agent.agent(), bp.net.shape.frame_bytes());
  sim::Env env;
  std::vector<uint8_t> actions;
  std::vector<float> rewards;
  std::string csv = "episode,config,blocked,steps,return,reached,trained\n";
  HilOutcome r;
  std::vector<uint32_t> steps_per_episode;
  for (uint32_t e = 0; e < config.episodes; ++e) {
    stepper.set_episode(e);
    const TrainingEpisode setup = episodes.at(e);
    const EpisodeLearned p = learn_episode(env, setup, stepper);
    actions.insert(actions.end(), p.actions.begin(), p.actions.end());
    rewards.insert(rewards.end(), p.rewards.begin(), p.rewards.end());
    steps_per_episode.push_back(p.steps);
    char row[160];
    std::snprintf(row, sizeof(row), "%u,%lld,%d,%u,%.6f,%d,%u\n", e + 1, static_cast<long long>(setup.index),
                  p.blocked ? 1 : 0, p.steps, p.ret, p.reached ? 1 : 0, p.trained);
    csv += row;
    r.steps += p.steps;
    if (progress) {
      const double wall = std::chrono::duration<double>(Clock::now() - started).count();
      char line[200];
      std::snprintf(line, sizeof(line), "hil: episode %u/%u  %llu steps  %.1f steps/s  %s  ETA %s", e + 1, config.episodes,
                    static_cast<unsigned long long>(r.steps), wall > 0 ? r.steps / wall : 0.0,
                    stepper.divergence().empty() ? "identical so far" : "DIVERGED",
                    host::format_duration(wall / (e + 1) * (config.episodes - e - 1)).c_str());
      progress->update(line, e + 1 == config.episodes);
    }
  }
  // The board's policy, and the host's.
  msg.assign(1, rl::kHilQuit);
  board.send(msg.data(), 1);
  board.receive(&tag, 1, "the board's policy");
  if (tag != rl::kHilPolicy) board.fail("the board answered tag " + std::to_string(tag) + " instead of its policy");
  uint8_t len[4];
  board.receive(len, 4, "the board's policy");
  const uint32_t d = lc.state_dim, k = lc.head.features;
  const size_t np = rl::FeatureDqn::param_floats(lc.head);
  const size_t expect = 4 * d + 4 * static_cast<size_t>(k) * d + 8 * k + 4 * np + 20;
  if (rl::get_u32(len) != expect) board.fail("the board's policy has " + std::to_string(rl::get_u32(len)) + " bytes, expected " + std::to_string(expect));
  std::vector<uint8_t> pol(expect);
  board.receive(pol.data(), pol.size(), "the board's policy");
  const int status = board.wait_exit(30.0);
  if (status != 0) board.fail("QEMU exited with status " + std::to_string(status) + " after the policy");
  std::vector<float> mean(d), matrix(static_cast<size_t>(k) * d), head(np);
  std::vector<double> values(k);
  size_t off = 0;
  auto take = [&](void* dst, size_t n) {
    std::memcpy(dst, pol.data() + off, n);
    off += n;
  };
  take(mean.data(), 4 * d);
  take(matrix.data(), 4 * matrix.size());
  take(values.data(), 8 * k);
  take(head.data(), 4 * np);
  uint8_t tail[20];
  take(tail, 20);
  const uint64_t board_env = rl::get_u32(tail) | static_cast<uint64_t>(rl::get_u32(tail + 4)) << 32;
  const uint64_t board_grad = rl::get_u32(tail + 8) | static_cast<uint64_t>(rl::get_u32(tail + 12)) << 32;
  const uint32_t board_rank = rl::get_u32(tail + 16);

  const rl::SlowFeatureLearner& hl = host_agent.agent().learner();
  std::vector<uint8_t> host_blob(rl::SlowFeatureLearner::policy_blob_bytes(lc)), board_blob(host_blob.size());
  HostControllerAgent board_copy(bp, lc, 0);
  const Status set = board_copy.agent().learner().set_policy(mean.data(), matrix.data(), values.data(), head.data());
  if (!set.is_ok()) throw std::runtime_error(std::string("hil: the board's policy: ") + set.message());
  const Result<size_t> bn = board_copy.agent().learner().save_policy(Span<uint8_t>(board_blob.data(), board_blob.size()));
  const Result<size_t> hn = hl.save_policy(Span<uint8_t>(host_blob.data(), host_blob.size()));
  std::string divergence = stepper.divergence();
  if (bn.is_ok() && hn.is_ok()) {
    host::write_file_atomic(out + "/board_policy.sfb", board_blob.data(), bn.value());
    host::write_file_atomic(out + "/host_policy.sfb", host_blob.data(), hn.value());
    if (divergence.empty() && (bn.value() != hn.value() || std::memcmp(board_blob.data(), host_blob.data(), bn.value()) != 0))
      divergence = "the final policies differ (board_policy.sfb vs host_policy.sfb)";
  } else if (divergence.empty() && bn.is_ok() != hn.is_ok()) {
    divergence = "one side has a policy snapshot, the other not";
  }
  if (divergence.empty() && (board_env != hl.env_steps() || board_grad != hl.head().grad_steps()))
    divergence = "step counters differ: board " + std::to_string(board_env) + " / " + std::to_string(board_grad) +
                 ", host " + std::to_string(hl.env_steps()) + " / " + std::to_string(hl.head().grad_steps());

  // Instruction counts: the image marks "backbone" and "learn" once per message.
  std::vector<uint64_t> per_step, per_step_grad, per_step_plain, backbone_i, learn_i;
  std::string steps_csv = "episode,step,trained,backbone_instructions,learn_instructions\n";
  uint64_t total_instructions = 0;
  if (!o.plugin.empty()) {
    std::vector<std::string> labels;
    {
      std::ifstream in(log_path);
      for (std::string l; std::getline(in, l);)
        if (l.rfind("@@mark ", 0) == 0) labels.push_back(l.substr(7));
    }
    std::vector<uint64_t> counts;
    {
      std::ifstream in(counts_path);
      for (std::string t; in >> t;) {
        if (t == "total") {
          in >> total_instructions;
          continue;
        }
        counts.push_back(std::stoull(t));
      }
    }
    if (labels.size() != counts.size())
      throw std::runtime_error("hil: " + std::to_string(labels.size()) + " marks printed but " + std::to_string(counts.size()) +
                               " counted (" + counts_path + ")");
    const std::vector<uint8_t>& trained = stepper.trained_flags();
    size_t step = 0, begin_i = 0;
    uint32_t ep = 0, in_ep = 0;
    uint64_t bb = 0;
    for (size_t i = 0; i < labels.size(); ++i) {
      if (labels[i] == "backbone") bb = counts[i];
      if (labels[i] != "learn") continue;
      // Messages in order: per episode one begin and steps_per_episode[ep] steps.
      const bool is_begin = in_ep == 0;
      const bool t = !is_begin && begin_i < trained.size() && trained[begin_i];
      if (!is_begin) ++begin_i;
      backbone_i.push_back(bb);
      learn_i.push_back(counts[i]);
      per_step.push_back(bb + counts[i]);
      (t ? per_step_grad : per_step_plain).push_back(bb + counts[i]);
      steps_csv += std::to_string(ep + 1) + "," + std::to_string(in_ep) + "," + (t ? "1" : "0") + "," + std::to_string(bb) + "," +
                   std::to_string(counts[i]) + "\n";
      ++step;
      if (ep < steps_per_episode.size() && in_ep == steps_per_episode[ep]) {
        ++ep;
        in_ep = 0;
      } else {
        ++in_ep;
      }
    }
  }
  host::write_text_atomic(out + "/episodes.csv", csv);
  host::write_text_atomic(out + "/steps.csv", steps_csv);
  host::write_npy(out + "/actions.npy", {actions.size()}, actions.data());
  host::write_npy(out + "/rewards.npy", {rewards.size()}, rewards.data());

  r.identical = divergence.empty();
  r.divergence = divergence;
  r.episodes = config.episodes;
  r.grad_steps = board_grad;
  r.wall_s = std::chrono::duration<double>(Clock::now() - started).count();
  nlohmann::json j;
  j["format"] = "slowfeat.hil";
  j["version"] = 1;
  j["image"] = fs::absolute(o.image).string();
  j["config"] = to_json(config);
  j["transfer_inputs"] = to_json(inputs);
  j["board"] = {{"model_id", board_id}, {"hidden", board_d}, {"learner_arena_bytes", board_arena},
                {"learner_arena_used", board_arena_used}, {"env_steps", board_env}, {"grad_steps", board_grad},
                {"whitening_rank", board_rank}};
  j["identical"] = r.identical;
  j["divergence"] = divergence;
  j["episodes"] = config.episodes;
  j["steps"] = r.steps;
  j["wall_s"] = r.wall_s;
  j["resources"] = controller_resources(config, bp);
  if (!o.plugin.empty()) {
    const Stats all = stats_of(per_step), grad = stats_of(per_step_grad), plain = stats_of(per_step_plain);
    j["instructions"] = {{"per_step", json_of(all)},
                         {"per_step_with_gradient_step", json_of(grad)},
                         {"per_step_without", json_of(plain)},
                         {"backbone", json_of(stats_of(backbone_i))},
                         {"learn", json_of(stats_of(learn_i))},
                         {"total", total_instructions},
                         {"note", "QEMU's executed guest instructions; ms at 600 MHz takes one instruction per cycle "
                                  "(an approximation: QEMU has no cycle model)"}};
    j["control_rate_hz_at_600mhz"] = {{"mean", all.mean > 0 ? kMhz * 1e6 / all.mean : 0.0},
                                      {"worst", all.max > 0 ? kMhz * 1e6 / all.max : 0.0}};
  }
  host::write_text_atomic(out + "/hil.json", j.dump(2) + "\n");
  r.summary = j;
  return r;
}

}  // namespace experiment
}  // namespace sf

// `slowfeat net`: the Q-network on the host. Moves weights between PyTorch (.npy per
// state_dict tensor) and slowfeat model files, runs a forward pass on frames, and prints
// the memory each part needs.
//   slowfeat net info    [--config paper|compact] [--extra K] [--batch B] [--replay N]
//   slowfeat net init    --config paper|compact [--extra K] [--seed S] --out DIR
//   slowfeat net forward --weights DIR|MODEL.sfb --frames frames.npy --out q.npy [--hidden h.npy] [--features f.npy]
//   slowfeat net import  --weights DIR --out MODEL.sfb
//   slowfeat net export  --model MODEL.sfb --out DIR
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "slowfeat/core/rng.h"
#include "slowfeat/host/net_forward.h"
#include "slowfeat/host/net_io.h"
#include "slowfeat/host/npy.h"
#include "slowfeat/nn/cnn.h"
#include "slowfeat/rl/dqn.h"

namespace sf {
namespace app {

namespace {

nn::CnnShape config_shape(const std::string& name, uint32_t extra) {
  if (name == "paper") return nn::with_extra(nn::kPaperCnn, extra);
  if (name == "compact") return nn::with_extra(nn::kCompactCnn, extra);
  throw UsageError("--config: unknown configuration '" + name + "' (paper, compact)");
}

void print_info(const nn::CnnShape& s, uint32_t batch, uint32_t replay) {
  rl::DqnConfig c;
  c.batch = batch;
  c.replay_capacity = replay;
  std::printf("network: %ux%ux%u -> conv %u, %u, %u -> fc %u (+%u features) -> %u\n", s.in_channels, s.in_size,
              s.in_size, s.conv1, s.conv2, s.conv3, s.hidden, s.extra, s.actions);
  std::printf("parameters           %10zu (%zu floats with 64-byte tensor alignment)\n", s.param_count(),
              s.param_floats());
  std::printf("MACs per frame       %10zu\n", s.macs_per_frame());
  std::printf("bytes: parameters    %10zu\n", s.param_bytes());
  std::printf("bytes: gradients     %10zu\n", s.param_bytes());
  std::printf("bytes: Adam moments  %10zu\n", 2 * s.param_bytes());
  std::printf("bytes: acting arena  %10zu (batch 1, activations + scratch)\n", nn::CnnWorkspace::arena_bytes(s, 1, false));
  std::printf("bytes: learning arena%10zu (batch %u: online fwd/bwd + target fwd, per task)\n",
              nn::CnnWorkspace::arena_bytes(s, batch, true) + nn::CnnWorkspace::arena_bytes(s, batch, false), batch);
  std::printf("bytes: replay buffer %10zu (%u transitions)\n",
              rl::ReplayBuffer::arena_bytes(replay, s.frame_bytes(), s.extra), replay);
  std::printf("bytes: DQN learner   %10zu (everything above, one arena)\n", rl::DqnAgent::arena_bytes(s, c));
  std::printf("bytes: checkpoint    %10zu (without replay), %zu (with)\n", rl::DqnAgent::state_blob_bytes(s, c, false),
              rl::DqnAgent::state_blob_bytes(s, c, true));
}

void run_forward(const std::string& weights, const std::string& frames_path, const std::string& features_path,
                 const std::string& out, std::string hidden_out) {
  const host::CnnModel m = host::load_cnn_weights(weights);
  const nn::CnnShape& s = m.shape;
  const host::NpyArray frames = host::read_npy(frames_path);
  if (!frames.holds<uint8_t>()) throw std::runtime_error("--frames '" + frames_path + "': expected uint8, found " + frames.descr);
  if (frames.shape.size() != 4 || frames.shape[1] != s.in_size || frames.shape[2] != s.in_size ||
      frames.shape[3] != s.in_channels)
    throw std::runtime_error("--frames '" + frames_path + "': expected N x " + std::to_string(s.in_size) + " x " +
                             std::to_string(s.in_size) + " x " + std::to_string(s.in_channels) + " frames");
  const size_t n = frames.shape[0];
  std::vector<float> feats;
  if (s.extra) {
    if (features_path.empty())
      throw UsageError("--features is required: the network takes " + std::to_string(s.extra) + " external features");
    const host::NpyArray f = host::read_npy(features_path);
    if (!f.holds<float>() || f.shape.size() != 2 || f.shape[0] != n || f.shape[1] != s.extra)
      throw std::runtime_error("--features '" + features_path + "': expected float32 " + std::to_string(n) + " x " +
                               std::to_string(s.extra));
    const float* p = f.data<float>(features_path);
    feats.assign(p, p + f.size());
  } else if (!features_path.empty()) {
    throw UsageError("--features given, but the network takes no external features");
  }
  std::vector<float> q(n * s.actions), h(n * s.hidden);
  host::CnnRunner runner(m);
  runner.forward(frames.data<uint8_t>(frames_path), n, s.extra ? feats.data() : nullptr, q.data(), h.data());
  if (hidden_out.empty()) {
    hidden_out = out;
    const size_t dot = hidden_out.rfind(".npy");
    hidden_out = (dot != std::string::npos && dot + 4 == hidden_out.size() ? hidden_out.substr(0, dot) : hidden_out) +
                 ".hidden.npy";
  }
  host::write_npy<float>(out, {n, s.actions}, q.data());
  host::write_npy<float>(hidden_out, {n, s.hidden}, h.data());
  std::printf("net forward: %zu frames -> %s (%zu x %u Q-values), %s (%zu x %u hidden)\n", n, out.c_str(), n, s.actions,
              hidden_out.c_str(), n, s.hidden);
}

}  // namespace

void add_net_command(CLI::App& app, ExitStatus& /*exit*/) {
  CLI::App* net = app.add_subcommand("net", "The Q-network: PyTorch interchange, forward pass, memory table");
  net->require_subcommand(1);

  struct Options {
    std::string config = "paper", out, weights, frames, features, hidden, model;
    uint32_t extra = 0, batch = 32, replay = 50000;
    uint64_t seed = 1234;
  };
  auto o = std::make_shared<Options>();

  CLI::App* info = net->add_subcommand("info", "Print the byte count of every part (parameters ... replay buffer)");
  info->add_option("--config", o->config, "paper or compact")->capture_default_str();
  info->add_option("--extra", o->extra, "external features concatenated to the hidden layer")->capture_default_str();
  info->add_option("--batch", o->batch, "learning batch")->capture_default_str();
  info->add_option("--replay", o->replay, "replay capacity (transitions)")->capture_default_str();
  info->callback([o] { print_info(config_shape(o->config, o->extra), o->batch, o->replay); });

  CLI::App* init = net->add_subcommand("init", "Write freshly initialised weights as state_dict .npy files");
  init->add_option("--config", o->config, "paper or compact")->capture_default_str();
  init->add_option("--extra", o->extra, "external features")->capture_default_str();
  init->add_option("--seed", o->seed, "Pcg32 seed of the weights")->capture_default_str();
  init->add_option("--out", o->out, "output directory")->required();
  init->callback([o] {
    host::CnnModel m;
    m.shape = config_shape(o->config, o->extra);
    m.params.assign(m.shape.param_floats(), 0.0f);
    Pcg32 rng(o->seed);
    nn::cnn_init_params(m.shape, m.params.data(), rng);
    host::export_cnn_npy(o->out, m);
    std::printf("net init: %s network (%zu parameters) -> %s\n", o->config.c_str(), m.shape.param_count(), o->out.c_str());
  });

  CLI::App* fwd = net->add_subcommand("forward", "Q-values and hidden activations of frames (N x H x W x 3 uint8)");
  fwd->add_option("--weights", o->weights, "directory of state_dict .npy files, or a model/checkpoint file")->required();
  fwd->add_option("--frames", o->frames, "frames.npy: N x 64 x 64 x 3 uint8")->required();
  fwd->add_option("--features", o->features, "features.npy: N x k float32 (networks with k > 0)");
  fwd->add_option("--out", o->out, "q.npy: N x actions float32")->required();
  fwd->add_option("--hidden", o->hidden, "hidden.npy: N x hidden float32 (default: <out>.hidden.npy)");
  fwd->callback([o] { run_forward(o->weights, o->frames, o->features, o->out, o->hidden); });

  CLI::App* imp = net->add_subcommand("import", "state_dict .npy directory -> slowfeat model file");
  imp->add_option("--weights", o->weights, "directory of .npy files")->required();
  imp->add_option("--out", o->out, "model file to write")->required();
  imp->callback([o] {
    const host::CnnModel m = host::import_cnn_npy(o->weights);
    host::write_cnn_model(o->out, m);
    std::printf("net import: %zu parameters -> %s\n", m.shape.param_count(), o->out.c_str());
  });

  CLI::App* exp = net->add_subcommand("export", "slowfeat model file or learner checkpoint -> state_dict .npy directory");
  exp->add_option("--model", o->model, "model file or dqn-learner checkpoint")->required();
  exp->add_option("--out", o->out, "output directory")->required();
  exp->callback([o] {
    const host::CnnModel m = host::read_cnn_model(o->model);
    host::export_cnn_npy(o->out, m);
    std::printf("net export: %zu parameters -> %s\n", m.shape.param_count(), o->out.c_str());
  });
}

}  // namespace app
}  // namespace sf

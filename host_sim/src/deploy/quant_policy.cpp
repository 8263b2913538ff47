#include "slowfeat/deploy/quant_policy.h"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "slowfeat/core/arena.h"
#include "slowfeat/core/blob.h"
#include "slowfeat/core/fpu.h"
#include "slowfeat/experiment/run_dir.h"
#include "slowfeat/host/files.h"
#include "slowfeat/host/npy.h"
#include "slowfeat/nn/cnn.h"
#include "slowfeat/quant/policy_runner.h"

namespace sf {
namespace deploy {

namespace {

bool is_dir(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}
bool is_file(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}
std::string under(const std::string& dir, const std::string& p) {
  return !p.empty() && p[0] == '/' ? p : dir + "/" + p;
}
nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("'" + path + "': cannot read");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error("'" + path + "': not valid JSON (" + e.what() + ")");
  }
}

void check(const Status& s, const std::string& what) {
  if (!s.is_ok()) throw std::runtime_error(what + ": " + s.message());
}

host::CnnModel load_weights(const std::string& path) {
  if (is_dir(path)) return host::import_cnn_npy(path);
  return host::read_cnn_model(path);
}

}  // namespace

PolicySource resolve_policy_source(const std::string& path) {
  PolicySource s;
  if (is_file(path) || (is_dir(path) && is_file(path + "/0.weight.npy"))) {
    s.weights = path;
    s.how = "weights";
    return s;
  }
  if (!is_dir(path)) throw std::runtime_error("'" + path + "': neither a weights file/directory nor a run directory");
  // A run directory of slowfeat train, read through its own type (experiment/run_dir.h): the
  // best checkpoint by validation, else the newest; the transfer inputs its manifest records.
  const experiment::RunDir dir(path);
  if (!dir.has_manifest()) throw std::runtime_error("'" + path + "': a directory without weights or run.json");
  const nlohmann::json manifest = dir.read_manifest();
  const std::string eval = dir.file("evaluation.json");
  if (is_file(eval)) {
    const nlohmann::json j = read_json(eval);
    if (j.contains("best_checkpoint")) {
      if (!j["best_checkpoint"].is_string())
        throw std::runtime_error("'" + eval + "': best_checkpoint must be a path (string)");
      s.weights = under(path, j["best_checkpoint"].get<std::string>());
      s.how = "best_checkpoint of " + eval;
    }
  }
  if (s.weights.empty()) {
    const std::vector<experiment::CheckpointFile> cps = dir.checkpoints();
    if (cps.empty())
      throw std::runtime_error("'" + path + "': a run directory without evaluation.json best_checkpoint or checkpoints/episode-*.sfb");
    s.weights = cps.back().path;
    s.how = "newest checkpoint in " + dir.file("checkpoints");
  }
  if (manifest.contains("transfer_inputs") && manifest["transfer_inputs"].is_object()) {
    const nlohmann::json& t = manifest["transfer_inputs"];
    s.mode = t.value("mode", std::string("none"));
    if (s.mode != "none") {
      s.transfer = true;
      if (!t.contains("source_model") || !t["source_model"].is_string())
        throw std::runtime_error("'" + dir.file("run.json") + "': transfer_inputs.source_model must name the source network");
      s.source_model = under(path, t["source_model"].get<std::string>());
      if (s.mode != "full") {
        if (!t.contains("projection") || !t["projection"].is_string())
          throw std::runtime_error("'" + dir.file("run.json") + "': transfer mode '" + s.mode + "' needs transfer_inputs.projection");
        s.projection = under(path, t["projection"].get<std::string>());
      }
    }
  }
  return s;
}

quant::FloatPolicy FloatPolicyHost::view() const {
  quant::FloatPolicy f;
  f.net_shape = net.shape;
  f.net_params = net.params.data();
  f.transfer = transfer;
  if (transfer) {
    f.source_shape = source.shape;
    f.source_params = source.params.data();
    f.projection = &projection;
  }
  return f;
}

FloatPolicyHost load_float_policy(const PolicySource& s) {
  FloatPolicyHost f;
  f.net = load_weights(s.weights);
  f.description = s.weights + " (" + s.how + ")";
  if (!s.transfer) {
    if (f.net.shape.extra > 0)
      f.description += ", " + std::to_string(f.net.shape.extra) + " external features";
    return f;
  }
  f.transfer = true;
  f.source = load_weights(s.source_model);
  const uint32_t d = f.source.shape.hidden, k = f.net.shape.extra;
  if (k == 0)
    throw std::runtime_error("'" + s.weights + "': a transfer policy's network needs extra inputs (its head has none)");
  uint32_t pd = d, pk = k;
  features::ProjectionMethod method = features::ProjectionMethod::kPca;
  std::vector<uint8_t> bytes;
  Result<BlobReader> reader = Status(StatusCode::kNotFound, "");
  if (!s.projection.empty()) {
    bytes = host::read_file(s.projection);
    reader = BlobReader::open(Span<const uint8_t>(bytes.data(), bytes.size()), features::kProjectionBlobKind);
    check(reader.status(), s.projection);
    check(features::peek_projection(reader.value(), &pd, &pk, &method), s.projection);
    if (pd != d || pk != k)
      throw std::runtime_error("'" + s.projection + "': maps " + std::to_string(pd) + " -> " + std::to_string(pk) +
                               " but the source hidden layer has " + std::to_string(d) + " units and the network takes " +
                               std::to_string(k) + " features");
  } else if (k != d) {
    throw std::runtime_error("transfer mode 'full' needs k = source hidden (" + std::to_string(d) + "), the network takes " +
                             std::to_string(k));
  }
  f.projection_memory.resize(features::Projection::arena_bytes(d, k));
  Arena arena(f.projection_memory.data(), f.projection_memory.size());
  Result<features::Projection> p = features::Projection::allocate(arena, d, k);
  check(p.status(), "projection");
  f.projection = p.value();
  if (reader.is_ok()) {
    check(features::load_projection(reader.value(), f.projection), s.projection);
  } else {  // "full": the hidden layer itself
    std::fill(f.projection.mean.begin(), f.projection.mean.end(), 0.0f);
    std::fill(f.projection.matrix.begin(), f.projection.matrix.end(), 0.0f);
    for (uint32_t i = 0; i < d; ++i) f.projection.matrix[static_cast<size_t>(i) * d + i] = 1.0f;
    std::fill(f.projection.values.begin(), f.projection.values.end(), 1.0);
  }
  f.description += "; transfer '" + s.mode + "' from " + s.source_model + (s.projection.empty() ? "" : " via " + s.projection);
  return f;
}

Frames read_frames(const std::string& path, const nn::CnnShape& s) {
  host::NpyArray a = host::read_npy(path);
  if (!a.holds<uint8_t>()) throw std::runtime_error("'" + path + "': expected uint8 frames, found " + a.descr);
  if (a.shape.size() != 4 || a.shape[1] != s.in_size || a.shape[2] != s.in_size || a.shape[3] != s.in_channels)
    throw std::runtime_error("'" + path + "': expected N x " + std::to_string(s.in_size) + " x " + std::to_string(s.in_size) +
                             " x " + std::to_string(s.in_channels) + " frames");
  if (a.shape[0] == 0) throw std::runtime_error("'" + path + "': no frames");
  Frames f;
  f.count = a.shape[0];
  f.frame_bytes = s.frame_bytes();
  f.data = std::move(a.bytes);
  return f;
}

namespace {

// Float forward in batches, with a callback that sees every batch's workspaces.
struct FloatRunner {
  const FloatPolicyHost& f;
  static constexpr uint32_t kBatch = 32;
  std::vector<uint8_t> net_mem, src_mem;
  nn::CnnWorkspace net_ws, src_ws;
  std::vector<float> feats;

  explicit FloatRunner(const FloatPolicyHost& p) : f(p) {
    enable_flush_to_zero();
    net_mem.resize(nn::CnnWorkspace::arena_bytes(f.net.shape, kBatch, false) + 64);
    Arena a(net_mem.data(), net_mem.size());
    check(net_ws.init(f.net.shape, kBatch, false, a), "float forward");
    if (f.transfer) {
      src_mem.resize(nn::CnnWorkspace::arena_bytes(f.source.shape, kBatch, false) + 64);
      Arena b(src_mem.data(), src_mem.size());
      check(src_ws.init(f.source.shape, kBatch, false, b), "float forward (source)");
    }
    feats.resize(static_cast<size_t>(kBatch) * f.net.shape.extra);
  }

  // Runs frames [i0, i0 + b); `extra` rows for a network with external features.
  void run(const Frames& frames, size_t i0, uint32_t b, const float* extra) {
    std::vector<const uint8_t*> ptrs(b);
    for (uint32_t i = 0; i < b; ++i) ptrs[i] = frames.frame(i0 + i);
    const float* x = nullptr;
    if (f.transfer) {
      nn::cnn_load_frames(f.source.shape, ptrs.data(), b, src_ws.x0);
      nn::cnn_forward(f.source.shape, f.source.params.data(), b, nullptr, src_ws);
      for (uint32_t i = 0; i < b; ++i)
        f.projection.apply(src_ws.z + static_cast<size_t>(i) * f.source.shape.head_in(),
                           feats.data() + static_cast<size_t>(i) * f.net.shape.extra);
      x = feats.data();
    } else if (f.net.shape.extra > 0) {
      x = extra + i0 * f.net.shape.extra;
    }
    nn::cnn_load_frames(f.net.shape, ptrs.data(), b, net_ws.x0);
    nn::cnn_forward(f.net.shape, f.net.params.data(), b, x, net_ws);
  }
};

void observe_cnn(quant::RangeObserver obs[4], const nn::CnnShape& s, const nn::CnnWorkspace& ws, uint32_t b) {
  for (int l = 0; l < 3; ++l) obs[l].observe(ws.act[l], nn::conv_out_floats(s, l, b));
  for (uint32_t i = 0; i < b; ++i) obs[3].observe(ws.z + static_cast<size_t>(i) * s.head_in(), s.hidden);
}

quant::CnnRanges ranges_of(const quant::RangeObserver obs[4], const CalibrationOptions& o) {
  quant::CnnRanges r;
  for (int l = 0; l < 3; ++l) r.act[l] = obs[l].range(o.method, o.percentile);
  r.hidden = obs[3].range(o.method, o.percentile);
  return r;
}

}  // namespace

quant::PolicyRanges calibrate(const FloatPolicyHost& f, const Frames& frames, const CalibrationOptions& o) {
  if (f.net.shape.extra > 0 && !f.transfer)
    throw std::runtime_error("calibration of a network with external features needs those features (not supported "
                             "here: export a transfer run, or a network without extra inputs)");
  FloatRunner r(f);
  auto observers = std::make_unique<quant::RangeObserver[]>(10);
  quant::RangeObserver* net = observers.get();
  quant::RangeObserver* src = observers.get() + 4;
  quant::RangeObserver& feat = observers[8];
  const int passes = o.method == quant::CalibrationMethod::kPercentile ? 2 : 1;
  for (int pass = 0; pass < passes; ++pass) {
    if (pass == 1)
      for (int i = 0; i < 9; ++i) observers[i].begin_histogram();
    for (size_t i0 = 0; i0 < frames.count; i0 += FloatRunner::kBatch) {
      const uint32_t b = static_cast<uint32_t>(std::min<size_t>(FloatRunner::kBatch, frames.count - i0));
      r.run(frames, i0, b, nullptr);
      observe_cnn(net, f.net.shape, r.net_ws, b);
      if (f.transfer) {
        observe_cnn(src, f.source.shape, r.src_ws, b);
        feat.observe(r.feats.data(), static_cast<size_t>(b) * f.net.shape.extra);
      }
    }
  }
  quant::PolicyRanges ranges;
  ranges.net = ranges_of(net, o);
  if (f.transfer) {
    ranges.source = ranges_of(src, o);
    ranges.features = feat.range(o.method, o.percentile);
  }
  return ranges;
}

QuantPolicyHost QuantPolicyHost::quantize(const FloatPolicyHost& f, const quant::PolicyRanges& r) {
  QuantPolicyHost q;
  const quant::FloatPolicy view = f.view();
  q.memory_ = std::make_shared<std::vector<uint8_t>>(quant::QuantPolicyStorage::arena_bytes(view));
  Arena arena(q.memory_->data(), q.memory_->size());
  quant::QuantPolicyStorage storage;
  check(storage.quantize(view, r, arena), "quantisation of " + f.description);
  q.policy_ = storage.policy();
  return q;
}

QuantPolicyHost QuantPolicyHost::read(const std::string& path) {
  QuantPolicyHost q;
  const std::vector<uint8_t> bytes = host::read_file(path);
  // 16-byte aligned storage: the views are read in place by the kernels.
  q.memory_ = std::make_shared<std::vector<uint8_t>>(bytes.size() + 16);
  uint8_t* base = q.memory_->data();
  const size_t skew = (16 - reinterpret_cast<uintptr_t>(base) % 16) % 16;
  std::memcpy(base + skew, bytes.data(), bytes.size());
  Result<quant::QuantPolicy> p = quant::load_policy(Span<const uint8_t>(base + skew, bytes.size()));
  check(p.status(), "'" + path + "'");
  q.policy_ = p.value();
  return q;
}

std::vector<uint8_t> QuantPolicyHost::blob() const {
  std::vector<uint8_t> out(quant::policy_blob_bytes(policy_));
  const Result<size_t> n = quant::save_policy(policy_, Span<uint8_t>(out.data(), out.size()));
  check(n.status(), "cnn-int8 blob");
  out.resize(n.value());
  return out;
}

void QuantPolicyHost::write(const std::string& path) const {
  const std::vector<uint8_t> b = blob();
  host::write_file_atomic(path, b.data(), b.size());
}

PolicyOutputs int8_forward(const quant::QuantPolicy& p, const Frames& frames, const float* extra, quant::KernelPath path) {
  quant::PolicyRunner runner;
  std::vector<uint64_t> arena((quant::PolicyRunner::arena_bytes(p, path) + 7) / 8);
  check(runner.init(p, Span<uint8_t>(reinterpret_cast<uint8_t*>(arena.data()), arena.size() * 8), path), "int8 forward");
  PolicyOutputs o;
  o.actions = p.net.shape.actions;
  o.hidden = runner.backbone_hidden_size();
  o.features = p.net.shape.extra;
  const size_t n = frames.count;
  o.q.resize(n * o.actions);
  o.q_acc.resize(n * o.actions);
  o.greedy.resize(n);
  o.hidden8.resize(n * o.hidden);
  o.features8.resize(n * o.features);
  const bool external = !p.transfer && p.net.shape.extra > 0;
  if (external && !extra) throw std::runtime_error("int8 forward: this network needs its external features");
  for (size_t i = 0; i < n; ++i) {
    check(runner.run(frames.frame(i), external ? extra + i * o.features : nullptr), "int8 forward");
    runner.q_values(o.q.data() + i * o.actions);
    std::memcpy(o.q_acc.data() + i * o.actions, runner.q_acc(), o.actions * sizeof(int32_t));
    o.greedy[i] = runner.greedy_action();
    std::memcpy(o.hidden8.data() + i * o.hidden, runner.backbone_hidden(), o.hidden);
    if (o.features) std::memcpy(o.features8.data() + i * o.features, runner.features(), o.features);
  }
  return o;
}

PolicyOutputs float_forward(const FloatPolicyHost& f, const Frames& frames, const float* extra) {
  if (f.net.shape.extra > 0 && !f.transfer && !extra)
    throw std::runtime_error("float forward: this network needs its external features");
  FloatRunner r(f);
  PolicyOutputs o;
  o.actions = f.net.shape.actions;
  o.hidden = f.transfer ? f.source.shape.hidden : f.net.shape.hidden;
  o.features = f.net.shape.extra;
  o.q.resize(frames.count * o.actions);
  o.greedy.resize(frames.count);
  for (size_t i0 = 0; i0 < frames.count; i0 += FloatRunner::kBatch) {
    const uint32_t b = static_cast<uint32_t>(std::min<size_t>(FloatRunner::kBatch, frames.count - i0));
    r.run(frames, i0, b, extra);
    for (uint32_t i = 0; i < b; ++i) {
      const float* q = r.net_ws.q + static_cast<size_t>(i) * o.actions;
      std::copy(q, q + o.actions, o.q.begin() + (i0 + i) * o.actions);
      o.greedy[i0 + i] = static_cast<uint32_t>(std::max_element(q, q + o.actions) - q);
    }
  }
  return o;
}

Agreement compare(const PolicyOutputs& a, const PolicyOutputs& b) {
  if (a.actions != b.actions || a.greedy.size() != b.greedy.size())
    throw std::runtime_error("compare: outputs of different policies or frame counts");
  Agreement g;
  g.frames = a.greedy.size();
  double sum = 0.0;
  for (size_t i = 0; i < g.frames; ++i) {
    g.same_action += a.greedy[i] == b.greedy[i] ? 1 : 0;
    for (uint32_t j = 0; j < a.actions; ++j) {
      const double e = std::fabs(static_cast<double>(a.q[i * a.actions + j]) - b.q[i * a.actions + j]);
      g.max_abs_q_error = std::max(g.max_abs_q_error, e);
      g.q_range = std::max(g.q_range, std::fabs(static_cast<double>(b.q[i * a.actions + j])));
      sum += e;
    }
  }
  g.mean_abs_q_error = g.frames ? sum / (static_cast<double>(g.frames) * a.actions) : 0.0;
  return g;
}

AgreementDifficulty agreement_difficulty(const PolicyOutputs& flt, double max_abs_q_error) {
  AgreementDifficulty d;
  std::vector<size_t> count(flt.actions, 0);
  for (uint32_t g : flt.greedy) ++count[g];
  for (uint32_t a = 0; a < flt.actions; ++a)
    if (count[a] > count[d.common_action]) d.common_action = a;
  d.common_share = flt.greedy.empty() ? 0.0 : static_cast<double>(count[d.common_action]) / flt.greedy.size();
  for (size_t i = 0; i < flt.greedy.size(); ++i) {
    float best = -3e38f, second = -3e38f;
    for (uint32_t a = 0; a < flt.actions; ++a) {
      const float q = flt.q[i * flt.actions + a];
      if (q > best) second = best, best = q;
      else if (q > second) second = q;
    }
    d.close_calls += (best - second) < 2.0 * max_abs_q_error ? 1 : 0;
  }
  return d;
}

namespace {

// Rows of `o` whose task is t.
PolicyOutputs rows_of_task(const PolicyOutputs& o, const std::vector<int32_t>& task, int32_t t) {
  PolicyOutputs s;
  s.actions = o.actions;
  for (size_t i = 0; i < task.size(); ++i) {
    if (task[i] != t) continue;
    s.greedy.push_back(o.greedy[i]);
    s.q.insert(s.q.end(), o.q.begin() + i * o.actions, o.q.begin() + (i + 1) * o.actions);
  }
  return s;
}

nlohmann::json agreement_json(const Agreement& a) {
  return {{"frames", a.frames}, {"greedy_action_agreement", a.agreement()}, {"max_abs_q_error", a.max_abs_q_error},
          {"mean_abs_q_error", a.mean_abs_q_error}, {"max_abs_q", a.q_range}};
}

}  // namespace

Int8FloatComparison compare_int8_with_float(const FloatPolicyHost& flt, const QuantPolicyHost& q,
                                            const std::string& model_path, const Frames& frames,
                                            const std::vector<int32_t>* tasks, const std::string& tasks_file) {
  if (q.policy().net.shape.actions != flt.net.shape.actions || q.policy().transfer != flt.transfer)
    throw std::runtime_error("--model '" + model_path + "' is not a quantisation of " + flt.description);
  if (tasks && tasks->size() != frames.count)
    throw std::runtime_error("--tasks '" + tasks_file + "': expected " + std::to_string(frames.count) +
                             " int32 task ids, got " + std::to_string(tasks->size()));
  const PolicyOutputs a = int8_forward(q.policy(), frames);
  const PolicyOutputs b = float_forward(flt, frames);
  Int8FloatComparison c;
  c.all = compare(a, b);
  c.difficulty = agreement_difficulty(b, c.all.max_abs_q_error);
  if (tasks)
    for (int32_t id = 0; id < 2; ++id) c.per_task[id] = compare(rows_of_task(a, *tasks, id), rows_of_task(b, *tasks, id));
  return c;
}

nlohmann::json to_json(const Int8FloatComparison& c) {
  nlohmann::json j = {{"all", agreement_json(c.all)},
                      {"float_most_common_action",
                       {{"action", c.difficulty.common_action}, {"share", c.difficulty.common_share}}},
                      {"close_calls", c.difficulty.close_calls}};
  for (int id = 0; id < 2; ++id)
    if (c.per_task[id].frames) j[id == 0 ? "primary" : "secondary"] = agreement_json(c.per_task[id]);
  return j;
}

std::vector<uint8_t> raw_outputs(const PolicyOutputs& o) {
  const size_t n = o.greedy.size();
  const size_t per = o.actions * sizeof(int32_t) + o.hidden + o.features;
  std::vector<uint8_t> out(n * per);
  for (size_t i = 0; i < n; ++i) {
    uint8_t* p = out.data() + i * per;
    std::memcpy(p, o.q_acc.data() + i * o.actions, o.actions * sizeof(int32_t));
    std::memcpy(p + o.actions * sizeof(int32_t), o.hidden8.data() + i * o.hidden, o.hidden);
    if (o.features) std::memcpy(p + o.actions * sizeof(int32_t) + o.hidden, o.features8.data() + i * o.features, o.features);
  }
  return out;
}

}  // namespace deploy
}  // namespace sf

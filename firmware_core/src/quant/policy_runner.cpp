#include "slowfeat/quant/policy_runner.h"

#include <cstring>

#include "kernels_impl.h"

namespace sf {
namespace quant {

namespace {

const char* const kNetSteps[5] = {"conv1", "conv2", "conv3", "fc1", "head"};
const char* const kSourceSteps[4] = {"source.conv1", "source.conv2", "source.conv3", "source.fc1"};

PerChannel per_channel(const QuantLayer& l) { return PerChannel{l.multiplier, l.shift}; }

void conv(KernelPath path, const QuantLayer& l, const int8_t* in, int8_t* out, void* scratch, RowOrder order) {
  detail::run_conv2d_s8(path, l.conv, l.params, per_channel(l), in, l.weights, l.bias, out, scratch, order);
}

void fc(KernelPath path, const QuantLayer& l, const int8_t* in, int8_t* out, int32_t* acc, void* scratch) {
  detail::run_fully_connected_s8(path, l.fc, l.params, per_channel(l), in, l.weights, l.bias, out, acc, scratch);
}

// uint8 pixels -> int8 (p - 128), a word at a time.
void load_frame(const uint8_t* frame, size_t bytes, int8_t* out) {
  size_t i = 0;
  for (; i + 4 <= bytes; i += 4) {
    uint32_t w;
    std::memcpy(&w, frame + i, 4);
    w ^= 0x80808080u;
    std::memcpy(out + i, &w, 4);
  }
  for (; i < bytes; ++i) out[i] = static_cast<int8_t>(frame[i] ^ 0x80u);
}

}  // namespace

ArenaPlan PolicyRunner::plan_for(const QuantPolicy& m, KernelPath path) {
  if (!validate_policy(m).is_ok()) return ArenaPlan{};  // ok = false: no plan from dims that do not hold
  return plan_policy(m.net.shape, m.transfer, m.transfer ? m.source.shape : m.net.shape, path);
}

Status PolicyRunner::init(const QuantPolicy& m, Span<uint8_t> arena, KernelPath path) {
  return init_with_plan(m, arena, path, plan_for(m, path));
}

Status PolicyRunner::init_with_plan(const QuantPolicy& m, Span<uint8_t> arena, KernelPath path, const ArenaPlan& plan) {
  model_ = nullptr;
  if (!kernel_path_available(path)) return Status(StatusCode::kInvalidArgument, "policy runner: kernel path not compiled in");
  SF_RETURN_IF_ERROR(validate_policy(m));
  const ArenaPlan expected = plan_for(m, path);
  for (int s = 0; s < expected.steps; ++s)
    if (plan.steps != expected.steps || plan.scratch_bytes[s] < expected.scratch_bytes[s])
      return Status(StatusCode::kInvalidArgument, "policy runner: the plan does not fit this model and path");
  if (!plan.ok) return Status(StatusCode::kInvalidArgument, "policy runner: no arena plan for this model");
  if (!arena.data() || arena.size() < plan.total_bytes)
    return Status(StatusCode::kOutOfMemory, "policy runner: arena smaller than the plan");
  if (reinterpret_cast<uintptr_t>(arena.data()) % kPlanAlign != 0)
    return Status(StatusCode::kInvalidArgument, "policy runner: arena not 8-byte aligned");
  plan_ = plan;
  path_ = path;
  base_ = arena.data();
  auto at = [&](PlanTensor t) { return reinterpret_cast<int8_t*>(base_ + plan_.offset_of(t)); };
  frame_ = at(PlanTensor::kFrame);
  for (int l = 0; l < 3; ++l) {
    src_act_[l] = reinterpret_cast<int8_t*>(base_ + plan_.offset[tensor_index(PlanTensor::kSrcAct1) + l]);
    act_[l] = reinterpret_cast<int8_t*>(base_ + plan_.offset[tensor_index(PlanTensor::kAct1) + l]);
  }
  src_hidden_ = at(PlanTensor::kSrcHidden);
  concat_ = at(PlanTensor::kConcat);
  q_acc_ = reinterpret_cast<int32_t*>(base_ + plan_.offset_of(PlanTensor::kQAcc));
  model_ = &m;
  return Status::ok();
}

void PolicyRunner::run_backbone(const QuantCnn& n, int step0, const int8_t* frame, int8_t* const act[3],
                                int8_t* hidden, const char* const names[4]) {
  const int8_t* in = frame;
  for (int l = 0; l < 3; ++l) {
    const int t = tensor_index(act == src_act_ ? PlanTensor::kSrcAct1 : PlanTensor::kAct1) + l;
    conv(path_, n.conv[l], in, act[l], base_ + plan_.scratch_offset(step0 + l), plan_.order[t]);
    in = act[l];
    step_done(names[l]);
  }
  fc(path_, n.fc1, in, hidden, nullptr, base_ + plan_.scratch_offset(step0 + 3));
  step_done(names[3]);
}

Status PolicyRunner::run(const uint8_t* frame, const float* extra) {
  if (!model_) return Status(StatusCode::kInvalidArgument, "policy runner: run() before a successful init()");
  if (!frame) return Status(StatusCode::kInvalidArgument, "policy runner: null frame");
  const QuantPolicy& m = *model_;
  const bool wants_extra = !m.transfer && m.net.shape.extra > 0;
  if (wants_extra != (extra != nullptr))
    return Status(StatusCode::kInvalidArgument, wants_extra ? "policy runner: this network needs its extra features"
                                                            : "policy runner: extra features given to a network without them");
  if (extra) {
    for (uint32_t i = 0; i < m.net.shape.extra; ++i)
      if (!(extra[i] == extra[i]) || extra[i] > 3.0e38f || extra[i] < -3.0e38f)
        return Status(StatusCode::kNumerical, "policy runner: NaN or infinite extra feature");
  }
  load_frame(frame, m.net.shape.frame_bytes(), frame_);
  int step = 0;
  if (m.transfer) {
    run_backbone(m.source, 0, frame_, src_act_, src_hidden_, kSourceSteps);
    fc(path_, m.projection, src_hidden_, concat_ + m.net.shape.hidden, nullptr, base_ + plan_.scratch_offset(4));
    step_done("projection");
    step = 5;
  }
  run_backbone(m.net, step, frame_, act_, concat_, kNetSteps);
  if (extra) {
    const ActQuant& cq = m.concat();
    for (uint32_t i = 0; i < m.net.shape.extra; ++i) concat_[m.net.shape.hidden + i] = quantize_value(extra[i], cq);
  }
  fc(path_, m.net.head, concat_, nullptr, q_acc_, base_ + plan_.scratch_offset(step + 4));
  step_done(kNetSteps[4]);
  return Status::ok();
}

void PolicyRunner::q_values(float* q) const {
  if (!model_ || !q) return;
  for (uint32_t a = 0; a < model_->net.shape.actions; ++a) q[a] = model_->net.q_scale[a] * static_cast<float>(q_acc_[a]);
}

uint32_t PolicyRunner::greedy_action() const {
  if (!model_) return 0;
  uint32_t best = 0;
  float best_q = model_->net.q_scale[0] * static_cast<float>(q_acc_[0]);
  for (uint32_t a = 1; a < model_->net.shape.actions; ++a) {
    const float v = model_->net.q_scale[a] * static_cast<float>(q_acc_[a]);
    if (v > best_q) best_q = v, best = a;
  }
  return best;
}

}  // namespace quant
}  // namespace sf

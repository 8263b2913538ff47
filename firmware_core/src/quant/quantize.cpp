#include "slowfeat/quant/quantize.h"

#include <cmath>
#include <cstring>

namespace sf {
namespace quant {

// --- calibration ---

void RangeObserver::observe(const float* x, size_t n, size_t stride) {
  if (!x || stride == 0) return;
  if (!histogram_) {
    for (size_t i = 0; i < n; ++i) {
      const float v = x[i * stride];
      if (!(v == v)) continue;  // NaN says nothing about the range
      if (count_ == 0 || v < min_) min_ = v;
      if (count_ == 0 || v > max_) max_ = v;
      ++count_;
    }
    return;
  }
  const double lo = min_, width = static_cast<double>(max_) - min_;
  for (size_t i = 0; i < n; ++i) {
    const float v = x[i * stride];
    if (!(v == v)) continue;
    double pos = width > 0.0 ? (v - lo) / width * kBins : 0.0;
    if (pos < 0.0) pos = 0.0;
    uint32_t bin = static_cast<uint32_t>(pos);
    if (bin >= kBins) bin = kBins - 1;
    ++bins_[bin];
    ++hist_count_;
  }
}

void RangeObserver::begin_histogram() {
  histogram_ = true;
  hist_count_ = 0;
  for (uint32_t& b : bins_) b = 0;
}

double RangeObserver::quantile(double q) const {
  const double width = static_cast<double>(max_) - min_;
  if (hist_count_ == 0 || width <= 0.0) return q < 0.5 ? min_ : max_;
  const double target = q * static_cast<double>(hist_count_);
  double seen = 0.0;
  for (uint32_t b = 0; b < kBins; ++b) {
    const double next = seen + bins_[b];
    if (next >= target && bins_[b] > 0) {
      // Linear inside the bin.
      const double f = (target - seen) / bins_[b];
      return min_ + width * (b + f) / kBins;
    }
    seen = next;
  }
  return max_;
}

TensorRange RangeObserver::range(CalibrationMethod m, double percentile) const {
  TensorRange r;
  if (count_ == 0) return r;
  if (m == CalibrationMethod::kMinMax || !histogram_) {
    r.lo = min_;
    r.hi = max_;
    return r;
  }
  // Above 100, or NaN: the whole range (a NaN must not reach the quantile search).
  const double p = !(percentile <= 100.0) ? 1.0 : (percentile < 50.0 ? 0.5 : percentile / 100.0);
  r.lo = static_cast<float>(quantile(1.0 - p));
  r.hi = static_cast<float>(quantile(p));
  if (r.lo < min_) r.lo = min_;
  if (r.hi > max_) r.hi = max_;
  return r;
}

// --- weights ---

namespace {

constexpr double kZeroChannelBiasSteps = 1048576.0;  // 2^20

double round_half_away(double v) { return v < 0.0 ? -std::floor(-v + 0.5) : std::floor(v + 0.5); }

int32_t clamp_bias(double v) {
  if (!(v == v)) return 0;
  if (v > kMaxBiasMagnitude) return kMaxBiasMagnitude;
  if (v < -kMaxBiasMagnitude) return -kMaxBiasMagnitude;
  return static_cast<int32_t>(v);
}

}  // namespace

void quantize_channels(const float* w, const float* b, uint32_t rows, uint32_t cols, float input_scale, int8_t* wq,
                       int32_t* bq, float* scale) {
  if (w == nullptr || wq == nullptr || bq == nullptr || scale == nullptr) return;
  const double s_in = input_scale > 0.0f ? input_scale : 1.0;
  for (uint32_t r = 0; r < rows; ++r) {
    const float* row = w + static_cast<size_t>(r) * cols;
    double amax = 0.0;
    for (uint32_t c = 0; c < cols; ++c) {
      const double a = std::fabs(static_cast<double>(row[c]));
      if (a > amax && std::isfinite(a)) amax = a;
    }
    const double bias = b ? static_cast<double>(b[r]) : 0.0;
    double s = amax / kWeightMax;
    if (amax == 0.0) s = bias != 0.0 ? std::fabs(bias) / (s_in * kZeroChannelBiasSteps) : 1.0;
    // The bias must fit in kMaxBiasMagnitude steps of s_in * s.
    const double need = std::fabs(bias) / (s_in * kMaxBiasMagnitude);
    if (s < need) s = need;
    if (s < kMinScale) s = kMinScale;
    const float sf = static_cast<float>(s);
    scale[r] = sf;
    for (uint32_t c = 0; c < cols; ++c) {
      double q = std::isfinite(row[c]) ? round_half_away(row[c] / static_cast<double>(sf)) : 0.0;
      if (q > kWeightMax) q = kWeightMax;
      if (q < -kWeightMax) q = -kWeightMax;
      wq[static_cast<size_t>(r) * cols + c] = static_cast<int8_t>(q);
    }
    bq[r] = clamp_bias(round_half_away(bias / (s_in * static_cast<double>(sf))));
  }
}

void interleave_k4(const int8_t* rows_major, uint32_t rows, uint32_t cols, int8_t* out) {
  if (rows_major == nullptr || out == nullptr) return;
  const uint32_t kp = pad4(cols);
  std::memset(out, 0, static_cast<size_t>(rows) * kp);
  for (uint32_t r = 0; r < rows; ++r)
    for (uint32_t k = 0; k < cols; ++k)
      out[(static_cast<size_t>(k / 4) * rows + r) * 4 + (k % 4)] = rows_major[static_cast<size_t>(r) * cols + k];
}

// --- the policy ---

namespace {

struct Work {
  Arena& arena;
  bool ok = true;
  template <typename T>
  T* take(size_t n) {
    T* p = arena.allocate_array<T>(n, 16).data();
    ok = ok && p != nullptr;
    return p;
  }
};

// Bytes one layer's arrays take (worst case, alignment included), plus the float staging of
// its re-ordered weights.
size_t layer_bytes(uint32_t rows, uint32_t cols) {
  const size_t kp = pad4(cols);
  return Arena::worst_case_bytes(rows * kp, 16) + 4 * Arena::worst_case_bytes(rows * 4u, 16);
}

size_t staging_bytes(uint32_t rows, uint32_t cols) {
  return Arena::worst_case_bytes(static_cast<size_t>(rows) * cols * sizeof(float), 16) +
         Arena::worst_case_bytes(static_cast<size_t>(rows) * cols, 16);
}

// Arrays of one layer; quantises rows x cols weights `w` (row-major, inputs already in the
// int8 order) with bias `b`, requantising into `out` (or, for the head, into nothing).
void build_layer(Work& work, QuantLayer& l, const float* w, const float* b, uint32_t rows, uint32_t cols,
                 const ActQuant& in, const ActQuant* out, bool relu) {
  const uint32_t kp = pad4(cols);
  int8_t* wq = work.take<int8_t>(static_cast<size_t>(rows) * kp);
  int32_t* bq = work.take<int32_t>(rows);
  int32_t* mult = work.take<int32_t>(rows);
  int32_t* shift = work.take<int32_t>(rows);
  float* scale = work.take<float>(rows);
  // Staging for the row-major int8 weights, released right after.
  const size_t mark = work.arena.mark();
  int8_t* rows_major = work.take<int8_t>(static_cast<size_t>(rows) * cols);
  if (!work.ok) return;
  quantize_channels(w, b, rows, cols, in.scale, rows_major, bq, scale);
  interleave_k4(rows_major, rows, cols, wq);
  work.arena.rewind(mark);
  l.weights = wq;
  l.bias = bq;
  l.weight_scale = scale;
  l.input = in;
  l.params.input_zero_point = in.zero_point;
  if (out) {
    l.output = *out;
    for (uint32_t r = 0; r < rows; ++r) {
      const Multiplier m = quantize_multiplier(static_cast<double>(in.scale) * scale[r] / static_cast<double>(out->scale));
      mult[r] = m.multiplier;
      shift[r] = m.shift;
    }
    l.multiplier = mult;
    l.shift = shift;
    l.params.output_zero_point = out->zero_point;
    l.params.act_min = relu ? out->zero_point : kInt8Min;
    l.params.act_max = kInt8Max;
  } else {
    for (uint32_t r = 0; r < rows; ++r) mult[r] = shift[r] = 0;
    l.multiplier = mult;
    l.shift = shift;
    l.output = ActQuant{};
    l.params.output_zero_point = 0;
  }
}

ConvS8Dims conv_dims(const nn::CnnShape& s, int l) {
  ConvS8Dims d;
  d.in_h = d.in_w = s.size_before(l);
  d.in_c = s.conv_in(l);
  d.out_c = s.conv_out(l);
  return d;
}

// Quantises one network (conv1..fc1 and, if `head`, the head) with activation quantisations
// act[3], hidden (= fc1's output quantisation).
void build_cnn(Work& work, QuantCnn& n, const nn::CnnShape& s, const float* params, const ActQuant act[3],
               const ActQuant& hidden, bool head) {
  n.shape = s;
  const ActQuant* in = &kFrameQuant;
  for (int l = 0; l < 3; ++l) {
    QuantLayer& c = n.conv[l];
    c.op = LayerOp::kConv2d;
    c.conv = conv_dims(s, l);
    const uint32_t oc = c.conv.out_c, ic = c.conv.in_c, k = c.conv.k();
    // OIHW -> [o][(kh, kw, ci)]. The float staging of re-ordered weights stays in the arena
    // (arena_bytes() counts it): quantisation runs on the host, where that is cheap.
    float* w = work.take<float>(static_cast<size_t>(oc) * k);
    if (!work.ok) return;
    const float* src = params + s.tensor_offset(2 * l);
    for (uint32_t o = 0; o < oc; ++o)
      for (uint32_t ci = 0; ci < ic; ++ci)
        for (uint32_t kk = 0; kk < 9; ++kk) w[static_cast<size_t>(o) * k + kk * ic + ci] = src[(o * ic + ci) * 9 + kk];
    build_layer(work, c, w, params + s.tensor_offset(2 * l + 1), oc, k, *in, &act[l], true);
    in = &act[l];
  }
  // fc1: float inputs in CHW flatten order (c, h, w) -> int8 order (h, w, c).
  n.fc1.op = LayerOp::kFullyConnected;
  n.fc1.fc = FcS8Dims{s.flat(), s.hidden};
  {
    const uint32_t c3 = s.conv3, hw = s.size_after(2) * s.size_after(2), flat = s.flat();
    float* w = work.take<float>(static_cast<size_t>(s.hidden) * flat);
    if (!work.ok) return;
    const float* src = params + s.tensor_offset(6);
    for (uint32_t o = 0; o < s.hidden; ++o)
      for (uint32_t c = 0; c < c3; ++c)
        for (uint32_t p = 0; p < hw; ++p)
          w[static_cast<size_t>(o) * flat + p * c3 + c] = src[static_cast<size_t>(o) * flat + c * hw + p];
    build_layer(work, n.fc1, w, params + s.tensor_offset(7), s.hidden, flat, act[2], &hidden, true);
  }
  n.has_head = head;
  if (!head) return;
  n.head.op = LayerOp::kFullyConnected;
  n.head.fc = FcS8Dims{s.head_in(), s.actions};
  build_layer(work, n.head, params + s.tensor_offset(8), params + s.tensor_offset(9), s.actions, s.head_in(), hidden,
              nullptr, false);
  float* qs = work.take<float>(s.actions);
  if (!work.ok) return;
  for (uint32_t a = 0; a < s.actions; ++a) qs[a] = hidden.scale * n.head.weight_scale[a];
  n.q_scale = qs;
}

size_t cnn_bytes(const nn::CnnShape& s, bool head) {
  size_t b = 0;
  for (int l = 0; l < 3; ++l) {
    const uint32_t k = s.conv_in(l) * 9;
    b += layer_bytes(s.conv_out(l), k) + staging_bytes(s.conv_out(l), k);
  }
  b += layer_bytes(s.hidden, s.flat()) + staging_bytes(s.hidden, s.flat());
  if (head) b += layer_bytes(s.actions, s.head_in()) + staging_bytes(s.actions, s.head_in()) +
                 Arena::worst_case_bytes(s.actions * 4u, 16);
  return b;
}

void act_quants(const CnnRanges& r, ActQuant act[3]) {
  for (int l = 0; l < 3; ++l) act[l] = choose_act_quant(0.0f, r.act[l].hi);  // after a ReLU: [0, hi]
}

}  // namespace

size_t QuantPolicyStorage::arena_bytes(const FloatPolicy& f) {
  size_t b = cnn_bytes(f.net_shape, true);
  if (f.transfer) {
    b += cnn_bytes(f.source_shape, false);
    const uint32_t d = f.source_shape.hidden, k = f.net_shape.extra;
    b += layer_bytes(k, d) + staging_bytes(k, d) + Arena::worst_case_bytes(k * 4u, 16);
  }
  return b;
}

Status QuantPolicyStorage::quantize(const FloatPolicy& f, const PolicyRanges& r, Arena& arena) {
  if (!f.net_params) return Status(StatusCode::kInvalidArgument, "quantize: no network parameters");
  // The shapes the float network accepts (CnnWorkspace::init checks the same), before any
  // size is computed from them.
  SF_RETURN_IF_ERROR(nn::check_cnn_shape(f.net_shape));
  if (f.transfer) SF_RETURN_IF_ERROR(nn::check_cnn_shape(f.source_shape));
  if (f.transfer) {
    if (!f.source_params || !f.projection) return Status(StatusCode::kInvalidArgument, "quantize: transfer without source or projection");
    if (f.projection->input_dim != f.source_shape.hidden || f.projection->output_dim != f.net_shape.extra ||
        f.net_shape.extra == 0)
      return Status(StatusCode::kShapeMismatch,
                    "quantize: the projection must map the source hidden layer to the new network's k inputs");
    if (f.source_shape.in_size != f.net_shape.in_size || f.source_shape.in_channels != f.net_shape.in_channels)
      return Status(StatusCode::kShapeMismatch, "quantize: source and new network see different frames");
  }
  Work work{arena};
  QuantPolicy p;
  // The concatenation [hidden ; features] shares one quantisation; without extra inputs it is
  // the hidden layer alone (after ReLU: [0, hi]).
  TensorRange cat = r.net.hidden;
  cat.lo = 0.0f;
  if (f.net_shape.extra > 0) {
    if (r.features.lo < cat.lo) cat.lo = r.features.lo;
    if (r.features.hi > cat.hi) cat.hi = r.features.hi;
  }
  const ActQuant concat = choose_act_quant(cat.lo, cat.hi);
  ActQuant act[3];
  act_quants(r.net, act);
  build_cnn(work, p.net, f.net_shape, f.net_params, act, concat, true);
  p.transfer = f.transfer;
  if (f.transfer) {
    ActQuant sact[3];
    act_quants(r.source, sact);
    const ActQuant shidden = choose_act_quant(0.0f, r.source.hidden.hi);
    build_cnn(work, p.source, f.source_shape, f.source_params, sact, shidden, false);
    const features::Projection& pr = *f.projection;
    const uint32_t k = pr.output_dim, d = pr.input_dim;
    // y = W (h - mean) = W h + b with b = -W mean (computed in double).
    float* bias = work.take<float>(k);
    if (!work.ok) return Status(StatusCode::kOutOfMemory, "quantize: arena too small");
    for (uint32_t i = 0; i < k; ++i) {
      double s = 0.0;
      for (uint32_t j = 0; j < d; ++j) s += static_cast<double>(pr.matrix[static_cast<size_t>(i) * d + j]) * pr.mean[j];
      bias[i] = static_cast<float>(-s);
    }
    p.projection.op = LayerOp::kFullyConnected;
    p.projection.fc = FcS8Dims{d, k};
    build_layer(work, p.projection, pr.matrix.data(), bias, k, d, shidden, &concat, false);
    p.projection_method = static_cast<uint32_t>(pr.method);
  }
  if (!work.ok) return Status(StatusCode::kOutOfMemory, "quantize: arena too small");
  SF_RETURN_IF_ERROR(validate_policy(p));
  policy_ = p;
  return Status::ok();
}

}  // namespace quant
}  // namespace sf

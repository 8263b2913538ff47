#include "slowfeat/quant/model.h"

#include "slowfeat/quant/arena_plan.h"

#include <cstring>

namespace sf {
namespace quant {

namespace {

const char* const kLayerNames[5] = {"conv1", "conv2", "conv3", "fc1", "head"};

bool int8_range(int32_t v) { return v >= kInt8Min && v <= kInt8Max; }

// "<a>.<b>" into out (no stdio on the controller: newlib's may allocate).
void join(char* out, size_t cap, const char* a, const char* b) {
  size_t n = 0;
  for (const char* s = a; *s && n + 1 < cap; ++s) out[n++] = *s;
  if (n + 1 < cap) out[n++] = '.';
  for (const char* s = b; *s && n + 1 < cap; ++s) out[n++] = *s;
  out[n] = '\0';
}

Status invalid(const char* what) { return Status(StatusCode::kInvalidArgument, what); }

Status check_layer(const QuantLayer& l, bool head) {
  if (!l.weights || !l.bias || !l.weight_scale) return invalid("quantised model: a layer lacks weights, bias or scales");
  if (!head && (!l.multiplier || !l.shift)) return invalid("quantised model: a layer lacks its multipliers");
  const S8Params& p = l.params;
  if (!int8_range(p.input_zero_point) || !int8_range(p.output_zero_point) || !int8_range(p.act_min) ||
      !int8_range(p.act_max) || p.act_min > p.act_max)
    return invalid("quantised model: zero point or clamp outside int8");
  if (p.input_zero_point != l.input.zero_point || (!head && p.output_zero_point != l.output.zero_point))
    return invalid("quantised model: zero points disagree with the tensor quantisation");
  if (!(l.input.scale > 0.0f) || (!head && !(l.output.scale > 0.0f)))
    return invalid("quantised model: a scale is not positive");
  const uint32_t n = l.out_channels();
  for (uint32_t c = 0; c < n; ++c) {
    if (l.bias[c] > kMaxBiasMagnitude || l.bias[c] < -kMaxBiasMagnitude)
      return invalid("quantised model: bias beyond +-2^24");
    if (head) continue;
    if (l.multiplier[c] < 0 || l.shift[c] < -31 || l.shift[c] > 30)
      return invalid("quantised model: multiplier or shift out of range");
  }
  return Status::ok();
}

bool same_conv(const ConvS8Dims& a, const ConvS8Dims& b) {
  return a.in_h == b.in_h && a.in_w == b.in_w && a.in_c == b.in_c && a.out_c == b.out_c && a.kernel == b.kernel &&
         a.stride == b.stride && a.pad == b.pad;
}

// The layers of `s`, as the quantiser builds them (the arena plan's own derivation).
ConvS8Dims expected_conv(const nn::CnnShape& s, int l) { return plan_detail::conv_dims(s, l); }

Status check_cnn(const QuantCnn& n, bool need_head) {
  const nn::CnnShape& s = n.shape;
  if (s.in_channels == 0 || s.in_size == 0 || s.conv1 == 0 || s.conv2 == 0 || s.conv3 == 0 || s.hidden == 0 ||
      s.actions == 0)
    return invalid("quantised model: zero dimension in the network shape");
  if (s.in_size > 1024 || s.in_channels > 16 || s.hidden > 65536 || s.extra > 65536 || s.actions > 1024)
    return invalid("quantised model: network shape beyond the supported range");
  for (int l = 0; l < 3; ++l) {
    const QuantLayer& c = n.conv[l];
    if (c.op != LayerOp::kConv2d || !same_conv(c.conv, expected_conv(s, l)))
      return invalid("quantised model: conv layer dims disagree with the shape");
    SF_RETURN_IF_ERROR(check_layer(c, false));
    const ActQuant& in = l == 0 ? kFrameQuant : n.conv[l - 1].output;
    if (c.input.zero_point != in.zero_point || c.input.scale != in.scale)
      return invalid("quantised model: a layer's input quantisation is not its predecessor's output");
  }
  if (n.fc1.op != LayerOp::kFullyConnected || n.fc1.fc.in != s.flat() || n.fc1.fc.out != s.hidden)
    return invalid("quantised model: fc1 dims disagree with the shape");
  SF_RETURN_IF_ERROR(check_layer(n.fc1, false));
  if (n.fc1.input.zero_point != n.conv[2].output.zero_point || n.fc1.input.scale != n.conv[2].output.scale)
    return invalid("quantised model: fc1's input quantisation is not conv3's output");
  if (need_head != n.has_head) return invalid("quantised model: head present where none belongs, or missing");
  if (!n.has_head) return Status::ok();
  if (n.head.op != LayerOp::kFullyConnected || n.head.fc.in != s.head_in() || n.head.fc.out != s.actions)
    return invalid("quantised model: head dims disagree with the shape");
  if (!n.q_scale) return invalid("quantised model: head lacks its Q scales");
  SF_RETURN_IF_ERROR(check_layer(n.head, true));
  if (n.head.input.zero_point != n.fc1.output.zero_point || n.head.input.scale != n.fc1.output.scale)
    return invalid("quantised model: the head's input quantisation is not fc1's output");
  return Status::ok();
}

// --- blob records ---

struct Writer {
  BlobWriter& w;
  char name[48];
  Status add(const char* prefix, const char* field, DType t, uint32_t n, const void* data) {
    join(name, sizeof(name), prefix, field);
    return w.add(name, t, Shape(n), data);
  }
};

Status save_layer(Writer& w, const char* prefix, const QuantLayer& l, bool head) {
  const uint32_t n = l.out_channels();
  const uint32_t wb = static_cast<uint32_t>(l.weight_bytes());
  SF_RETURN_IF_ERROR(w.add(prefix, "weight", DType::kI8, wb, l.weights));
  SF_RETURN_IF_ERROR(w.add(prefix, "bias", DType::kI32, n, l.bias));
  if (!head) {
    SF_RETURN_IF_ERROR(w.add(prefix, "mult", DType::kI32, n, l.multiplier));
    SF_RETURN_IF_ERROR(w.add(prefix, "shift", DType::kI32, n, l.shift));
  }
  SF_RETURN_IF_ERROR(w.add(prefix, "wscale", DType::kF32, n, l.weight_scale));
  const float scales[2] = {l.input.scale, l.output.scale};
  SF_RETURN_IF_ERROR(w.add(prefix, "scale", DType::kF32, 2, scales));
  const int32_t zp[4] = {l.params.input_zero_point, l.params.output_zero_point, l.params.act_min, l.params.act_max};
  return w.add(prefix, "zp", DType::kI32, 4, zp);
}

size_t layer_record_bytes(const QuantLayer& l, bool head) {
  const size_t n = l.out_channels();
  size_t r = blob_record_bytes(l.weight_bytes()) + blob_record_bytes(4 * n) + blob_record_bytes(4 * n) +
             blob_record_bytes(2 * 4) + blob_record_bytes(4 * 4);
  if (!head) r += 2 * blob_record_bytes(4 * n);
  return r;
}

Status save_cnn(BlobWriter& bw, const char* who, const QuantCnn& n) {
  Writer w{bw, {}};
  char prefix[24];
  for (int l = 0; l < 4; ++l) {
    join(prefix, sizeof(prefix), who, kLayerNames[l]);
    SF_RETURN_IF_ERROR(save_layer(w, prefix, l < 3 ? n.conv[l] : n.fc1, false));
  }
  if (!n.has_head) return Status::ok();
  join(prefix, sizeof(prefix), who, "head");
  SF_RETURN_IF_ERROR(save_layer(w, prefix, n.head, true));
  return w.add(who, "qscale", DType::kF32, n.shape.actions, n.q_scale);
}

size_t cnn_record_bytes(const QuantCnn& n) {
  size_t r = 0;
  for (int l = 0; l < 3; ++l) r += layer_record_bytes(n.conv[l], false);
  r += layer_record_bytes(n.fc1, false);
  if (n.has_head) r += layer_record_bytes(n.head, true) + blob_record_bytes(4u * n.shape.actions);
  return r;
}

struct Reader {
  const BlobReader& r;
  char name[48];
  // A view of record "<prefix>.<field>" holding exactly n elements of type t.
  Status view(const char* prefix, const char* field, DType t, size_t n, const void** out) {
    join(name, sizeof(name), prefix, field);
    const Result<BlobTensor> rec = r.find(name);
    if (!rec.is_ok()) return Status(StatusCode::kNotFound, "cnn-int8 blob: a layer record is missing");
    const BlobTensor& b = rec.value();
    if (b.dtype != t || b.shape.size() != n || b.data_bytes != n * dtype_size(t))
      return Status(StatusCode::kShapeMismatch, "cnn-int8 blob: a layer record has the wrong type or size");
    *out = b.data;
    return Status::ok();
  }
};

Status load_layer(Reader& r, const char* prefix, QuantLayer& l, bool head) {
  const uint32_t n = l.out_channels();
  const void* p = nullptr;
  SF_RETURN_IF_ERROR(r.view(prefix, "weight", DType::kI8, l.weight_bytes(), &p));
  l.weights = static_cast<const int8_t*>(p);
  SF_RETURN_IF_ERROR(r.view(prefix, "bias", DType::kI32, n, &p));
  l.bias = static_cast<const int32_t*>(p);
  if (!head) {
    SF_RETURN_IF_ERROR(r.view(prefix, "mult", DType::kI32, n, &p));
    l.multiplier = static_cast<const int32_t*>(p);
    SF_RETURN_IF_ERROR(r.view(prefix, "shift", DType::kI32, n, &p));
    l.shift = static_cast<const int32_t*>(p);
  }
  SF_RETURN_IF_ERROR(r.view(prefix, "wscale", DType::kF32, n, &p));
  l.weight_scale = static_cast<const float*>(p);
  float scales[2];
  SF_RETURN_IF_ERROR(r.view(prefix, "scale", DType::kF32, 2, &p));
  std::memcpy(scales, p, sizeof(scales));
  int32_t zp[4];
  SF_RETURN_IF_ERROR(r.view(prefix, "zp", DType::kI32, 4, &p));
  std::memcpy(zp, p, sizeof(zp));
  l.input = ActQuant{scales[0], zp[0]};
  l.output = ActQuant{scales[1], zp[1]};
  l.params = S8Params{zp[0], zp[1], zp[2], zp[3]};
  return Status::ok();
}

// Layer dims of a network of shape s (so that the reader knows every record's size).
void set_dims(QuantCnn& n, const nn::CnnShape& s, bool head) {
  n.shape = s;
  for (int l = 0; l < 3; ++l) {
    n.conv[l].op = LayerOp::kConv2d;
    n.conv[l].conv = expected_conv(s, l);
  }
  n.fc1.op = LayerOp::kFullyConnected;
  n.fc1.fc = FcS8Dims{s.flat(), s.hidden};
  n.has_head = head;
  n.head.op = LayerOp::kFullyConnected;
  n.head.fc = FcS8Dims{s.head_in(), s.actions};
}

Status load_cnn(Reader& r, const char* who, QuantCnn& n) {
  char prefix[24];
  for (int l = 0; l < 4; ++l) {
    join(prefix, sizeof(prefix), who, kLayerNames[l]);
    SF_RETURN_IF_ERROR(load_layer(r, prefix, l < 3 ? n.conv[l] : n.fc1, false));
  }
  if (!n.has_head) return Status::ok();
  join(prefix, sizeof(prefix), who, "head");
  SF_RETURN_IF_ERROR(load_layer(r, prefix, n.head, true));
  const void* p = nullptr;
  SF_RETURN_IF_ERROR(r.view(who, "qscale", DType::kF32, n.shape.actions, &p));
  n.q_scale = static_cast<const float*>(p);
  return Status::ok();
}

void put_shape(uint32_t* m, const nn::CnnShape& s) {
  m[0] = s.in_channels, m[1] = s.in_size, m[2] = s.conv1, m[3] = s.conv2, m[4] = s.conv3, m[5] = s.hidden,
  m[6] = s.extra, m[7] = s.actions;
}
nn::CnnShape get_shape(const uint32_t* m) { return nn::CnnShape{m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7]}; }

constexpr uint32_t kMetaWords = 20;

}  // namespace

const char* layer_name(int index) { return index >= 0 && index < 5 ? kLayerNames[index] : ""; }

size_t QuantCnn::weight_bytes() const {
  size_t b = fc1.weight_bytes() + (has_head ? head.weight_bytes() : 0);
  for (const QuantLayer& c : conv) b += c.weight_bytes();
  return b;
}

size_t QuantCnn::macs() const {
  size_t m = fc1.macs() + (has_head ? head.macs() : 0);
  for (const QuantLayer& c : conv) m += c.macs();
  return m;
}

size_t QuantPolicy::weight_bytes() const {
  return net.weight_bytes() + (transfer ? source.weight_bytes() + projection.weight_bytes() : 0);
}

size_t QuantPolicy::macs() const { return net.macs() + (transfer ? source.macs() + projection.macs() : 0); }

Status validate_policy(const QuantPolicy& p) {
  SF_RETURN_IF_ERROR(check_cnn(p.net, true));
  if (p.net.fc1.params.act_min != p.net.fc1.output.zero_point)
    return invalid("quantised model: fc1 must end in a ReLU (act_min = output zero point)");
  if (!p.transfer) return Status::ok();
  SF_RETURN_IF_ERROR(check_cnn(p.source, false));
  const QuantLayer& pr = p.projection;
  if (p.source.shape.in_size != p.net.shape.in_size || p.source.shape.in_channels != p.net.shape.in_channels)
    return invalid("quantised model: source and new network see different frames");
  if (pr.op != LayerOp::kFullyConnected || pr.fc.in != p.source.shape.hidden || pr.fc.out != p.net.shape.extra ||
      pr.fc.out == 0)
    return invalid("quantised model: projection dims disagree with the source hidden layer or k");
  SF_RETURN_IF_ERROR(check_layer(pr, false));
  if (pr.input.zero_point != p.source.fc1.output.zero_point || pr.input.scale != p.source.fc1.output.scale)
    return invalid("quantised model: the projection's input is not the source hidden layer's quantisation");
  if (pr.output.zero_point != p.concat().zero_point || pr.output.scale != p.concat().scale)
    return invalid("quantised model: the projection must requantise into the concatenation's quantisation");
  return Status::ok();
}

size_t policy_blob_bytes(const QuantPolicy& p) {
  size_t r = blob_record_bytes(kMetaWords * 4) + cnn_record_bytes(p.net);
  if (p.transfer) r += cnn_record_bytes(p.source) + layer_record_bytes(p.projection, false);
  return blob_bytes_for(r);
}

Result<size_t> save_policy(const QuantPolicy& p, Span<uint8_t> out) {
  SF_RETURN_IF_ERROR(validate_policy(p));
  if (out.size() < policy_blob_bytes(p)) return Status(StatusCode::kOutOfMemory, "cnn-int8 blob: buffer too small");
  BlobWriter w(out, kQuantBlobKind);
  uint32_t meta[kMetaWords] = {};
  meta[0] = kQuantFormat;
  put_shape(meta + 1, p.net.shape);
  meta[9] = p.transfer ? 1u : 0u;
  if (p.transfer) put_shape(meta + 10, p.source.shape);
  meta[18] = p.projection_method;
  SF_RETURN_IF_ERROR(w.add("meta", DType::kU32, Shape(kMetaWords), meta));
  SF_RETURN_IF_ERROR(save_cnn(w, "net", p.net));
  if (p.transfer) {
    SF_RETURN_IF_ERROR(save_cnn(w, "source", p.source));
    Writer pw{w, {}};
    SF_RETURN_IF_ERROR(save_layer(pw, "projection", p.projection, false));
  }
  return w.finish();
}

Result<QuantPolicy> load_policy(Span<const uint8_t> blob) {
  const Result<BlobReader> opened = BlobReader::open(blob, kQuantBlobKind);
  if (!opened.is_ok()) return opened.status();
  const BlobReader& br = opened.value();
  uint32_t meta[kMetaWords];
  SF_RETURN_IF_ERROR(br.read("meta", DType::kU32, Shape(kMetaWords), meta));
  if (meta[0] != kQuantFormat) return Status(StatusCode::kBadVersion, "cnn-int8 blob: unknown quantisation format");
  if (meta[9] > 1) return Status(StatusCode::kCorrupt, "cnn-int8 blob: bad transfer flag");
  QuantPolicy p;
  set_dims(p.net, get_shape(meta + 1), true);
  p.transfer = meta[9] == 1;
  p.projection_method = meta[18];
  Reader r{br, {}};
  // Validate the shapes before sizing any record by them.
  if (p.net.shape.in_size > 1024 || p.net.shape.in_channels > 16 || p.net.shape.hidden > 65536 ||
      p.net.shape.extra > 65536 || p.net.shape.actions > 1024 || p.net.shape.conv1 > 4096 || p.net.shape.conv2 > 4096 ||
      p.net.shape.conv3 > 4096)
    return Status(StatusCode::kCorrupt, "cnn-int8 blob: network shape beyond the supported range");
  SF_RETURN_IF_ERROR(load_cnn(r, "net", p.net));
  if (p.transfer) {
    set_dims(p.source, get_shape(meta + 10), false);
    if (p.source.shape.in_size > 1024 || p.source.shape.in_channels > 16 || p.source.shape.hidden > 65536 ||
        p.source.shape.conv1 > 4096 || p.source.shape.conv2 > 4096 || p.source.shape.conv3 > 4096)
      return Status(StatusCode::kCorrupt, "cnn-int8 blob: source shape beyond the supported range");
    SF_RETURN_IF_ERROR(load_cnn(r, "source", p.source));
    p.projection.op = LayerOp::kFullyConnected;
    p.projection.fc = FcS8Dims{p.source.shape.hidden, p.net.shape.extra};
    SF_RETURN_IF_ERROR(load_layer(r, "projection", p.projection, false));
  }
  SF_RETURN_IF_ERROR(validate_policy(p));
  return p;
}

}  // namespace quant
}  // namespace sf

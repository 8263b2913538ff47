#include "slowfeat/deploy/quant_codegen.h"

#include <cctype>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "slowfeat/host/files.h"

namespace sf {
namespace deploy {

namespace {

bool valid_identifier(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  return true;
}

std::string hex_float(float v) {
  char b[40];
  std::snprintf(b, sizeof(b), "%af", static_cast<double>(v));
  return b;
}

// Arrays already written, so that the struct can refer to them by name.
struct Emitter {
  std::string src;

  void bytes(const std::string& name, const int8_t* p, size_t n) {
    // A string literal (with its terminating NUL: one byte more than the data).
    src += "alignas(16) const int8_t " + name + "[" + std::to_string(n + 1) + "] =\n";
    static const char* hex = "0123456789abcdef";
    const size_t per_line = 32;
    for (size_t i = 0; i < n; i += per_line) {
      src += "    \"";
      for (size_t j = i; j < n && j < i + per_line; ++j) {
        const uint8_t v = static_cast<uint8_t>(p[j]);
        src += "\\x";
        src += hex[v >> 4];
        src += hex[v & 15];
      }
      src += "\"\n";
    }
    if (n == 0) src += "    \"\"\n";
    src += ";\n";
  }
  void ints(const std::string& name, const int32_t* p, size_t n) {
    src += "alignas(16) const int32_t " + name + "[" + std::to_string(n) + "] = {";
    for (size_t i = 0; i < n; ++i) src += (i % 12 == 0 ? "\n    " : " ") + std::to_string(p[i]) + ",";
    src += "\n};\n";
  }
  void floats(const std::string& name, const float* p, size_t n) {
    src += "alignas(16) const float " + name + "[" + std::to_string(n) + "] = {";
    for (size_t i = 0; i < n; ++i) src += (i % 6 == 0 ? "\n    " : " ") + hex_float(p[i]) + ",";
    src += "\n};\n";
  }

  // Arrays of one layer; returns its initialiser (aggregate order of quant::QuantLayer).
  std::string layer(const std::string& prefix, const quant::QuantLayer& l, bool head) {
    const size_t n = l.out_channels();
    bytes(prefix + "_weight", l.weights, l.weight_bytes());
    ints(prefix + "_bias", l.bias, n);
    // The head's accumulators are dequantised, not requantised: it has no multipliers.
    const bool requant = !head && l.multiplier && l.shift;
    if (requant) {
      ints(prefix + "_mult", l.multiplier, n);
      ints(prefix + "_shift", l.shift, n);
    }
    floats(prefix + "_wscale", l.weight_scale, n);
    const std::string mult = requant ? prefix + "_mult" : "nullptr", shift = requant ? prefix + "_shift" : "nullptr";
    const quant::ConvS8Dims& c = l.conv;
    const quant::S8Params& p = l.params;
    char b[512];
    std::snprintf(b, sizeof(b),
                  "{sf::quant::LayerOp::%s, {%uu, %uu, %uu, %uu, %uu, %uu, %uu}, {%uu, %uu}, {%d, %d, %d, %d}, "
                  "{%s, %d}, {%s, %d}, %s_weight, %s_bias, %s, %s, %s_wscale}",
                  l.op == quant::LayerOp::kConv2d ? "kConv2d" : "kFullyConnected", c.in_h, c.in_w, c.in_c, c.out_c,
                  c.kernel, c.stride, c.pad, l.fc.in, l.fc.out, p.input_zero_point, p.output_zero_point, p.act_min,
                  p.act_max, hex_float(l.input.scale).c_str(), l.input.zero_point, hex_float(l.output.scale).c_str(),
                  l.output.zero_point, prefix.c_str(), prefix.c_str(), mult.c_str(), shift.c_str(), prefix.c_str());
    return b;
  }

  std::string empty_layer() {
    return "{sf::quant::LayerOp::kFullyConnected, {0u, 0u, 0u, 0u, 3u, 2u, 1u}, {0u, 0u}, {0, 0, -128, 127}, "
           "{0x1p+0f, 0}, {0x1p+0f, 0}, nullptr, nullptr, nullptr, nullptr, nullptr}";
  }

  std::string cnn(const std::string& who, const quant::QuantCnn& n, const std::string& shape_name) {
    std::string conv[3];
    for (int l = 0; l < 3; ++l) conv[l] = layer(who + "_" + quant::layer_name(l), n.conv[l], false);
    const std::string fc1 = layer(who + "_fc1", n.fc1, false);
    std::string head = empty_layer(), qscale = "nullptr";
    if (n.has_head) {
      head = layer(who + "_head", n.head, true);
      floats(who + "_qscale", n.q_scale, n.shape.actions);
      qscale = who + "_qscale";
    }
    return "{" + shape_name + ",\n   {" + conv[0] + ",\n    " + conv[1] + ",\n    " + conv[2] + "},\n   " + fc1 + ",\n   " +
           (n.has_head ? "true" : "false") + ",\n   " + head + ",\n   " + qscale + "}";
  }
};

std::string shape_literal(const nn::CnnShape& s) {
  char b[160];
  std::snprintf(b, sizeof(b), "sf::nn::CnnShape{%uu, %uu, %uu, %uu, %uu, %uu, %uu, %uu}", s.in_channels, s.in_size,
                s.conv1, s.conv2, s.conv3, s.hidden, s.extra, s.actions);
  return b;
}

}  // namespace

void write_policy_cpp(const std::string& dir, const quant::QuantPolicy& p, const CodegenOptions& o) {
  if (!valid_identifier(o.ns)) throw std::runtime_error("--namespace: '" + o.ns + "' is not a C++ identifier");
  if (o.name.empty() || o.name.find('/') != std::string::npos || o.name.find('.') != std::string::npos)
    throw std::runtime_error("--name: '" + o.name + "' must be a plain file name without extension");
  const Status st = quant::validate_policy(p);
  if (!st.is_ok()) throw std::runtime_error(std::string("export: ") + st.message());
  const nn::CnnShape& src_shape = p.transfer ? p.source.shape : p.net.shape;
  std::string h;
  h += "// Generated by `slowfeat export`: do not edit.\n";
  if (!o.provenance.empty()) h += "// " + o.provenance + "\n";
  h += "// The int8 policy as const arrays in flash (sf::quant::QuantPolicy, slowfeat/quant/model.h).\n";
  h += "#pragma once\n\n#include <cstddef>\n#include <cstdint>\n\n#include \"slowfeat/quant/model.h\"\n\nnamespace " + o.ns + " {\n\n";
  h += "constexpr sf::nn::CnnShape kNetShape = " + shape_literal(p.net.shape) + ";\n";
  h += std::string("constexpr bool kTransfer = ") + (p.transfer ? "true" : "false") + ";\n";
  h += "constexpr sf::nn::CnnShape kSourceShape = " + shape_literal(src_shape) + ";  // = kNetShape without transfer\n";
  h += "constexpr size_t kWeightBytes = " + std::to_string(p.weight_bytes()) + ";  // int8 weights\n";
  h += "constexpr size_t kMacs = " + std::to_string(p.macs()) + ";  // multiply-accumulates per frame\n";
  // The content id (experiment/transfer.h) of the model blob with these weights (what
  // `slowfeat export` writes as policy.sfb): a board image reports it, so the host can tell
  // which backbone it runs.
  std::vector<uint8_t> blob(quant::policy_blob_bytes(p));
  const Result<size_t> n = quant::save_policy(p, Span<uint8_t>(blob.data(), blob.size()));
  if (!n.is_ok()) throw std::runtime_error(std::string("export: ") + n.status().message());
  blob.resize(n.value());
  char crc[120];
  std::snprintf(crc, sizeof(crc), "constexpr uint32_t kBlobId = 0x%08xu;  // host::content_id of policy.sfb (host/files.h)\n",
                static_cast<unsigned>(host::content_id(blob)));
  h += crc;
  h += "extern const sf::quant::QuantPolicy kPolicy;\n\n}  // namespace " + o.ns + "\n";

  Emitter e;
  e.src += "// Generated by `slowfeat export`: do not edit.\n";
  if (!o.provenance.empty()) e.src += "// " + o.provenance + "\n";
  e.src += "#include \"" + o.name + ".h\"\n\n#include <cstdint>\n\n";
  // The weights are string literals of up to megabytes (ISO C++ promises compilers 65,536).
  e.src += "#pragma GCC diagnostic ignored \"-Woverlength-strings\"\n\nnamespace " + o.ns + " {\n\nnamespace {\n\n";
  const std::string net = e.cnn("net", p.net, "kNetShape");
  std::string source = "{kSourceShape, {" + e.empty_layer() + ", " + e.empty_layer() + ", " + e.empty_layer() + "}, " +
                       e.empty_layer() + ", false, " + e.empty_layer() + ", nullptr}";
  std::string projection = e.empty_layer();
  if (p.transfer) {
    source = e.cnn("source", p.source, "kSourceShape");
    projection = e.layer("projection", p.projection, false);
  }
  e.src += "\n}  // namespace\n\n";
  e.src += "// Constant-initialised (every member is a constant expression): .rodata, no constructor runs.\n";
  e.src += "extern const sf::quant::QuantPolicy kPolicy = {\n  " + net + ",\n  " + (p.transfer ? "true" : "false") +
           ",\n  " + source + ",\n  " + projection + ",\n  " + std::to_string(p.projection_method) + "u};\n\n}  // namespace " +
           o.ns + "\n";
  host::make_directories(dir);
  host::write_text_atomic(dir + "/" + o.name + ".h", h);
  host::write_text_atomic(dir + "/" + o.name + ".cpp", e.src);
}

}  // namespace deploy
}  // namespace sf

#include "slowfeat/host/net_io.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "slowfeat/core/blob.h"
#include "slowfeat/host/files.h"
#include "slowfeat/host/npy.h"

namespace sf {
namespace host {

namespace {

std::string shape_text(const std::vector<size_t>& s) {
  std::string t = "(";
  for (size_t i = 0; i < s.size(); ++i) t += (i ? ", " : "") + std::to_string(s[i]);
  return t + ")";
}

std::vector<size_t> dims_of(const Shape& s) {
  std::vector<size_t> d;
  for (int i = 0; i < s.rank; ++i) d.push_back(s.dims[i]);
  return d;
}

uint32_t dim(const NpyArray& a, size_t i, const std::string& path, size_t rank) {
  if (a.shape.size() != rank)
    throw std::runtime_error("'" + path + "': expected a rank-" + std::to_string(rank) + " tensor, found shape " +
                             shape_text(a.shape));
  return static_cast<uint32_t>(a.shape[i]);
}

}  // namespace

CnnModel import_cnn_npy(const std::string& dir) {
  std::vector<NpyArray> t(nn::CnnShape::kTensors);
  std::vector<std::string> paths(nn::CnnShape::kTensors);
  for (int i = 0; i < nn::CnnShape::kTensors; ++i) {
    paths[i] = dir + "/" + nn::cnn_tensor_name(i) + ".npy";
    t[i] = read_npy(paths[i]);
    if (!t[i].holds<float>())
      throw std::runtime_error("'" + paths[i] + "': expected float32 (<f4), found " + t[i].descr);
  }
  CnnModel m;
  nn::CnnShape& s = m.shape;
  s.conv1 = dim(t[0], 0, paths[0], 4);
  s.in_channels = dim(t[0], 1, paths[0], 4);
  s.conv2 = dim(t[2], 0, paths[2], 4);
  s.conv3 = dim(t[4], 0, paths[4], 4);
  s.hidden = dim(t[6], 0, paths[6], 2);
  const uint32_t flat = dim(t[6], 1, paths[6], 2);
  s.actions = dim(t[8], 0, paths[8], 2);
  const uint32_t head_in = dim(t[8], 1, paths[8], 2);
  if (head_in < s.hidden)
    throw std::runtime_error("'" + paths[8] + "': head input " + std::to_string(head_in) + " is smaller than the " +
                             std::to_string(s.hidden) + " hidden units of 7.weight");
  s.extra = head_in - s.hidden;
  const uint32_t side = s.conv3 ? static_cast<uint32_t>(std::lround(std::sqrt(static_cast<double>(flat) / s.conv3))) : 0;
  if (side == 0 || side * side * s.conv3 != flat)
    throw std::runtime_error("'" + paths[6] + "': " + std::to_string(flat) + " inputs are not " +
                             std::to_string(s.conv3) + " channels x a square map");
  s.in_size = side * 8;
  m.params.assign(s.param_floats(), 0.0f);
  for (int i = 0; i < nn::CnnShape::kTensors; ++i) {
    const std::vector<size_t> want = dims_of(s.tensor_shape(i));
    if (t[i].shape != want)
      throw std::runtime_error("'" + paths[i] + "': shape " + shape_text(t[i].shape) + " does not fit the network (" +
                               nn::cnn_tensor_name(i) + " must be " + shape_text(want) + ")");
    std::memcpy(m.params.data() + s.tensor_offset(i), t[i].data<float>(paths[i]), t[i].bytes.size());
  }
  return m;
}

void export_cnn_npy(const std::string& dir, const CnnModel& m) {
  make_directories(dir);
  for (int i = 0; i < nn::CnnShape::kTensors; ++i)
    write_npy<float>(dir + "/" + nn::cnn_tensor_name(i) + ".npy", dims_of(m.shape.tensor_shape(i)),
                     m.params.data() + m.shape.tensor_offset(i));
}

void write_cnn_model(const std::string& path, const CnnModel& m) {
  const nn::CnnShape& s = m.shape;
  size_t records = blob_record_bytes(8 * sizeof(uint32_t));
  for (int i = 0; i < nn::CnnShape::kTensors; ++i) records += blob_record_bytes(s.tensor_count(i) * sizeof(float));
  std::vector<uint8_t> out(blob_bytes_for(records));
  BlobWriter w(Span<uint8_t>(out.data(), out.size()), "cnn-model");
  const uint32_t sh[8] = {s.in_channels, s.in_size, s.conv1, s.conv2, s.conv3, s.hidden, s.extra, s.actions};
  (void)w.add("shape", DType::kU32, Shape(8), sh);
  for (int i = 0; i < nn::CnnShape::kTensors; ++i)
    (void)w.add(nn::cnn_tensor_name(i), DType::kF32, s.tensor_shape(i), m.params.data() + s.tensor_offset(i));
  const Result<size_t> n = w.finish();
  if (!n.is_ok()) throw std::runtime_error("'" + path + "': cannot encode the model: " + n.status().message());
  out.resize(n.value());
  write_file_atomic(path, out.data(), out.size());
}

CnnModel read_cnn_model(const std::string& path) {
  const std::vector<uint8_t> bytes = read_file(path);
  return cnn_model_from_blob(bytes.data(), bytes.size(), path);
}

CnnModel cnn_model_from_blob(const uint8_t* data, size_t size, const std::string& path) {
  Result<BlobReader> r = BlobReader::open(Span<const uint8_t>(data, size), nullptr);
  if (!r.is_ok())
    throw std::runtime_error("'" + path + "' is not a valid slowfeat blob: " + status_code_name(r.status().code()) +
                             ": " + r.status().message());
  const BlobReader& b = r.value();
  const bool learner = std::strcmp(b.kind(), "dqn-learner") == 0;
  if (!learner && std::strcmp(b.kind(), "cnn-model") != 0)
    throw std::runtime_error("'" + path + "' holds a '" + b.kind() + "' blob, not a cnn-model or dqn-learner");
  uint32_t sh[8];
  const Status st = b.read("shape", DType::kU32, Shape(8), sh);
  if (!st.is_ok()) throw std::runtime_error("'" + path + "': shape record: " + st.message());
  CnnModel m;
  m.shape = nn::CnnShape{sh[0], sh[1], sh[2], sh[3], sh[4], sh[5], sh[6], sh[7]};
  if (m.shape.in_size == 0 || m.shape.in_size % 8 != 0 || m.shape.actions == 0)
    throw std::runtime_error("'" + path + "': implausible network shape in the shape record");
  // Every record the shape calls for must be in the blob with exactly its shape before the
  // parameter block is allocated: its size comes from the shape record alone, and a damaged
  // one (CRC fixed up) could otherwise ask for terabytes. The records' own sizes are bounded
  // by the file.
  auto expect = [&](const char* name, const Shape& want, const std::string& what) {
    const Result<BlobTensor> t = b.find(name);
    if (!t.is_ok()) throw std::runtime_error("'" + path + "': " + what + ": " + t.status().message());
    if (t.value().dtype != DType::kF32 || t.value().shape != want)
      throw std::runtime_error("'" + path + "': " + what + ": blob: tensor has another dtype or shape than the shape record says");
  };
  const size_t floats = m.shape.param_floats();
  if (learner) {
    if (floats > 0xFFFFFFFFu) throw std::runtime_error("'" + path + "': implausible network shape in the shape record");
    expect("online", Shape(static_cast<uint32_t>(floats)), "online network");
  } else {
    for (int i = 0; i < nn::CnnShape::kTensors; ++i)
      expect(nn::cnn_tensor_name(i), m.shape.tensor_shape(i), std::string("tensor ") + nn::cnn_tensor_name(i));
  }
  m.params.assign(floats, 0.0f);
  if (learner) {
    const Status s = b.read("online", DType::kF32, Shape(static_cast<uint32_t>(floats)), m.params.data());
    if (!s.is_ok()) throw std::runtime_error("'" + path + "': online network: " + s.message());
    return m;
  }
  for (int i = 0; i < nn::CnnShape::kTensors; ++i) {
    const Status s = b.read(nn::cnn_tensor_name(i), DType::kF32, m.shape.tensor_shape(i),
                            m.params.data() + m.shape.tensor_offset(i));
    if (!s.is_ok()) throw std::runtime_error("'" + path + "': tensor " + nn::cnn_tensor_name(i) + ": " + s.message());
  }
  return m;
}

CnnModel load_cnn_weights(const std::string& path) {
  // A model file is a regular file; an .npy directory holds 0.weight.npy.
  std::FILE* f = std::fopen((path + "/0.weight.npy").c_str(), "rb");
  if (f) std::fclose(f);
  return f ? import_cnn_npy(path) : read_cnn_model(path);
}

}  // namespace host
}  // namespace sf

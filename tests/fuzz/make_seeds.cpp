// Writes the seed corpora of the fuzz targets with the project's own writers, one small valid
// input per form each reader accepts (plus a few near-misses), so fuzzing starts from the
// structures real files have:
//   fuzz_seeds OUT_DIR      -> OUT_DIR/fuzz_blob, OUT_DIR/fuzz_npy, OUT_DIR/fuzz_settings
// tools/fuzz/make_seeds.sh runs it into tests/fuzz/corpus (committed).
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "slowfeat/core/blob.h"
#include "slowfeat/experiment/profile.h"
#include "slowfeat/experiment/train_config.h"
#include "slowfeat/host/feature_fit.h"
#include "slowfeat/host/files.h"
#include "slowfeat/host/net_io.h"
#include "slowfeat/host/npy.h"

namespace {

using sf::host::write_npy;
using sf::host::write_text_atomic;

void blob_seeds(const std::string& dir) {
  // A projection (D = 6, k = 3), as `features fit` writes it.
  sf::host::OwnedProjection p(6, 3);
  for (size_t i = 0; i < p.proj.mean.size(); ++i) p.proj.mean[i] = 0.25f * static_cast<float>(i);
  for (size_t i = 0; i < p.proj.matrix.size(); ++i) p.proj.matrix[i] = static_cast<float>(i % 5) - 2.0f;
  for (size_t i = 0; i < p.proj.values.size(); ++i) p.proj.values[i] = 0.1 * static_cast<double>(i + 1);
  p.proj.method = sf::features::ProjectionMethod::kSfa;
  sf::host::write_projection_file(dir + "/projection.sfb", p.proj);

  // A tiny Q-network model blob (1 x 8 x 8 input, 2-2-2 convolutions, 4 hidden, 3 actions).
  sf::host::CnnModel m;
  m.shape = sf::nn::CnnShape{1, 8, 2, 2, 2, 4, 0, 3};
  m.params.assign(m.shape.param_floats(), 0.0f);
  for (size_t i = 0; i < m.params.size(); ++i) m.params[i] = 0.01f * static_cast<float>(i % 17);
  sf::host::write_cnn_model(dir + "/model.sfb", m);

  // A learner checkpoint as read_cnn_model reads it: the shape and the online network.
  std::vector<uint8_t> buf(1 << 16);
  {
    const uint32_t sh[8] = {1, 8, 2, 2, 2, 4, 0, 3};
    sf::BlobWriter w(sf::Span<uint8_t>(buf.data(), buf.size()), "dqn-learner");
    (void)w.add("shape", sf::DType::kU32, sf::Shape(8), sh);
    (void)w.add("online", sf::DType::kF32, sf::Shape(static_cast<uint32_t>(m.params.size())), m.params.data());
    const sf::Result<size_t> n = w.finish();
    if (!n.is_ok()) throw std::runtime_error(n.status().message());
    sf::host::write_file_atomic(dir + "/learner.sfb", buf.data(), n.value());
  }
  // Every dtype and rank 0..4 in one blob of another kind.
  {
    const double f8[2] = {1.5, -2.5};
    const int16_t i2[6] = {1, -2, 3, -4, 5, -6};
    const uint64_t u8[1] = {42};
    const uint8_t u1[8] = {0, 1, 2, 3, 4, 5, 6, 7};
    sf::BlobWriter w(sf::Span<uint8_t>(buf.data(), buf.size()), "misc");
    (void)w.add("scalar", sf::DType::kU64, sf::Shape(), u8);
    (void)w.add("vector", sf::DType::kF64, sf::Shape(2), f8);
    (void)w.add("matrix", sf::DType::kI16, sf::Shape(2, 3), i2);
    (void)w.add("cube", sf::DType::kU8, sf::Shape(2, 2, 2), u1);
    (void)w.add("tensor4", sf::DType::kU8, sf::Shape(1, 2, 2, 2), u1);
    (void)w.add("empty", sf::DType::kI32, sf::Shape(0, 3), nullptr);
    const sf::Result<size_t> n = w.finish();
    if (!n.is_ok()) throw std::runtime_error(n.status().message());
    sf::host::write_file_atomic(dir + "/misc.sfb", buf.data(), n.value());
  }
}

void npy_seeds(const std::string& dir) {
  const float f4[6] = {1, 2, 3, 4, 5, 6.5f};
  write_npy<float>(dir + "/f4_2x3.npy", {2, 3}, f4);
  const uint8_t u1[4] = {0, 127, 200, 255};
  write_npy<uint8_t>(dir + "/u1_4.npy", {4}, u1);
  const double f8[1] = {3.0};
  write_npy<double>(dir + "/f8_scalar.npy", {}, f8);
  const int64_t i8[1] = {0};
  write_npy<int64_t>(dir + "/i8_empty.npy", {0, 5}, i8);
  const int16_t i2[8] = {1, -1, 2, -2, 3, -3, 4, -4};
  write_npy<int16_t>(dir + "/i2_2x2x2.npy", {2, 2, 2}, i2);
  const bool b1[3] = {true, false, true};
  write_npy<bool>(dir + "/b1_3.npy", {3}, b1);
  // Format 2.0 (4-byte header length), as numpy writes for very long headers.
  std::string header = "{'descr': '<u4', 'fortran_order': False, 'shape': (2,), }";
  header.append((64 - (12 + header.size() + 1) % 64) % 64, ' ');
  header += '\n';
  std::string v2 = std::string("\x93NUMPY\x02\x00", 8);
  const uint32_t len = static_cast<uint32_t>(header.size());
  v2.append(reinterpret_cast<const char*>(&len), 4);
  v2 += header;
  v2.append(std::string("\x01\x00\x00\x00\x02\x00\x00\x00", 8));
  write_text_atomic(dir + "/u4_v2.npy", v2);
}

void settings_seeds(const std::string& dir) {
  sf::experiment::TrainConfig c;
  write_text_atomic(dir + "/train_defaults.json", sf::experiment::to_json(c).dump(1) + "\n");
  sf::experiment::TrainConfig t;
  t.task = "secondary";
  t.configs = 20;
  t.transfer.mode = "sfa";
  t.transfer.source = "/runs/source";
  t.transfer.projection = "/runs/features/sfa";
  write_text_atomic(dir + "/train_transfer.json", sf::experiment::to_json(t).dump() + "\n");
  const nlohmann::json run = {{"format", "slowfeat.run"}, {"version", 1}, {"stage", "train"},
                              {"config", {{"task", "primary"}, {"episodes", 5}, {"network", "compact"}}}};
  write_text_atomic(dir + "/run_manifest.json", run.dump() + "\n");
  write_text_atomic(dir + "/profile_quick.json", sf::experiment::to_json(sf::experiment::named_profile("quick")).dump(1) + "\n");
  write_text_atomic(dir + "/profile_partial.json",
                    "{\"profile\": \"quick\", \"grid\": {\"modes\": \"none,sfa\", \"configs\": \"20,50\", \"seeds\": 2},"
                    " \"features\": {\"k\": 8}, \"source\": {\"episodes\": 3, \"dqn\": {\"lr\": 0.001}}}\n");
  write_text_atomic(dir + "/set_batch.txt", "dqn.batch=32");
  write_text_atomic(dir + "/set_word.txt", "network=compact");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 2;
  }
  const std::string out = argv[1];
  try {
    for (const char* t : {"fuzz_blob", "fuzz_npy", "fuzz_settings"}) std::filesystem::create_directories(out + "/" + t);
    blob_seeds(out + "/fuzz_blob");
    npy_seeds(out + "/fuzz_npy");
    settings_seeds(out + "/fuzz_settings");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_seeds: %s\n", e.what());
    return 1;
  }
  std::printf("fuzz_seeds: wrote the seed corpora under %s\n", out.c_str());
  return 0;
}

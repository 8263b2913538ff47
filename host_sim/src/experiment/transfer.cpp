#include "slowfeat/experiment/transfer.h"

#include <filesystem>
#include <stdexcept>

#include "slowfeat/core/crc32.h"
#include "slowfeat/host/files.h"
#include "slowfeat/host/net_io.h"

namespace fs = std::filesystem;

namespace sf {
namespace experiment {
namespace {

features::ProjectionMethod method_of(const std::string& mode) {
  if (mode == "pca") return features::ProjectionMethod::kPca;
  if (mode == "sfa") return features::ProjectionMethod::kSfa;
  return features::ProjectionMethod::kIncSfa;
}

}  // namespace

uint32_t content_id(const std::vector<uint8_t>& bytes) {
  uint32_t h = 2166136261u;
  for (uint8_t b : bytes) h = (h ^ b) * 16777619u;
  return h;
}

uint32_t content_id_of_file(const std::string& path) { return content_id(host::read_file(path)); }

std::string resolve_source_model(const std::string& source) {
  std::error_code ec;
  if (!fs::is_directory(source, ec)) {
    if (!fs::exists(source, ec)) throw std::runtime_error("source '" + source + "' does not exist");
    return fs::absolute(source).string();
  }
  RunDir dir(source);
  if (!dir.has_manifest()) throw std::runtime_error("source '" + source + "' is a directory without run.json");
  if (!dir.exists("evaluation.json"))
    throw std::runtime_error("source run '" + source + "' has no evaluation.json: evaluate it first (slowfeat evaluate " +
                             source + "), the transfer uses its best checkpoint by validation");
  const nlohmann::json ev = read_json_file(dir.file("evaluation.json"));
  if (!ev.contains("best_checkpoint"))
    throw std::runtime_error(dir.file("evaluation.json") + ": no best_checkpoint");
  return fs::absolute(dir.file(ev["best_checkpoint"].get<std::string>())).string();
}

TransferSettings absolute_paths(TransferSettings s) {
  if (!s.source.empty()) s.source = fs::absolute(s.source).lexically_normal().string();
  if (!s.projection.empty()) s.projection = fs::absolute(s.projection).lexically_normal().string();
  return s;
}

TransferInputs resolve_transfer(const TransferSettings& s) {
  TransferInputs t;
  t.mode = s.mode;
  if (s.mode == "none") return t;
  if (s.mode == "controller")
    throw std::logic_error("resolve_transfer: mode controller is resolved by controller/controller_run.h");
  t.source_model = resolve_source_model(s.source);
  t.source_crc = host::file_crc32(t.source_model);
  const host::CnnModel m = host::read_cnn_model(t.source_model);
  t.k = m.shape.hidden;
  if (s.mode != "full") {
    t.projection = fs::is_directory(s.projection) ? s.projection + "/projection.sfb" : s.projection;
    std::vector<uint8_t> memory;
    const features::Projection p = read_projection(t.projection, &memory);
    if (p.method != method_of(s.mode))
      throw std::runtime_error(t.projection + " is a " + features::projection_method_name(p.method) +
                               " projection, transfer.mode is " + s.mode);
    if (p.input_dim != m.shape.hidden)
      throw std::runtime_error(t.projection + " projects " + std::to_string(p.input_dim) + "-d inputs; the source has " +
                               std::to_string(m.shape.hidden) + " hidden units");
    t.k = p.output_dim;
    t.projection_crc = host::file_crc32(t.projection);
  }
  return t;
}

nlohmann::json to_json(const TransferInputs& t) {
  nlohmann::json j = {{"mode", t.mode}, {"source_model", t.source_model}, {"source_crc", t.source_crc},
                      {"projection", t.projection}, {"projection_crc", t.projection_crc}, {"k", t.k}};
  if (!t.backbone.empty()) j["backbone"] = {{"file", t.backbone}, {"crc", t.backbone_crc}};
  return j;
}

TransferInputs transfer_inputs_from_json(const nlohmann::json& j) {
  TransferInputs t;
  t.mode = j.at("mode").get<std::string>();
  t.source_model = j.at("source_model").get<std::string>();
  t.source_crc = j.at("source_crc").get<uint32_t>();
  t.projection = j.at("projection").get<std::string>();
  t.projection_crc = j.at("projection_crc").get<uint32_t>();
  t.k = j.at("k").get<uint32_t>();
  if (j.contains("backbone")) {
    t.backbone = j["backbone"].at("file").get<std::string>();
    t.backbone_crc = j["backbone"].at("crc").get<uint32_t>();
  }
  return t;
}

void check_unchanged(const TransferInputs& t, const std::string& what) {
  if (t.mode == "none") return;
  // A controller run computes with its int8 backbone alone (checked below), quantised once.
  if (t.mode != "controller" && host::file_crc32(t.source_model) != t.source_crc)
    throw std::runtime_error(what + ": the source model " + t.source_model + " changed since this run started");
  if (!t.projection.empty() && host::file_crc32(t.projection) != t.projection_crc)
    throw std::runtime_error(what + ": the projection " + t.projection + " changed since this run started");
  if (!t.backbone.empty() && content_id_of_file(t.backbone) != t.backbone_crc)
    throw std::runtime_error(what + ": the int8 backbone " + t.backbone + " changed since this run started");
}

std::unique_ptr<SourceFeatures> make_source_features(const TransferInputs& t, uint32_t max_batch) {
  if (t.mode == "none") return nullptr;
  if (t.mode == "controller") throw std::logic_error("make_source_features: a controller run has no source features");
  return std::make_unique<SourceFeatures>(t.source_model, t.projection, max_batch);
}

RunPolicies run_policies(const RunDir& dir, uint32_t batch) {
  RunPolicies out;
  const nlohmann::json m = dir.read_manifest();
  if (m.contains("transfer_inputs")) {
    const TransferInputs t = transfer_inputs_from_json(m["transfer_inputs"]);
    check_unchanged(t, dir.path());
    out.features = make_source_features(t, batch);
  }
  SourceFeatures* features = out.features.get();
  out.factory = [features, batch](const CheckpointFile& f) -> std::unique_ptr<BatchPolicy> {
    host::CnnModel model = host::read_cnn_model(f.path);
    return std::make_unique<QNetworkPolicy>(model.shape, std::move(model.params), batch, features);
  };
  return out;
}

}  // namespace experiment
}  // namespace sf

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
  t.source_id = host::file_content_id(t.source_model);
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
    t.projection_id = host::file_content_id(t.projection);
  }
  return t;
}

nlohmann::json to_json(const TransferInputs& t) {
  const char* const source_key = t.by_crc32 ? "source_crc" : "source_id";
  const char* const projection_key = t.by_crc32 ? "projection_crc" : "projection_id";
  nlohmann::json j = {{"mode", t.mode},       {"source_model", t.source_model}, {source_key, t.source_id},
                      {"projection", t.projection}, {projection_key, t.projection_id}, {"k", t.k}};
  if (!t.backbone.empty()) j["backbone"] = {{"file", t.backbone}, {"id", t.backbone_id}};
  return j;
}

TransferInputs transfer_inputs_from_json(const nlohmann::json& j) {
  TransferInputs t;
  t.mode = j.at("mode").get<std::string>();
  t.source_model = j.at("source_model").get<std::string>();
  t.by_crc32 = !j.contains("source_id") && j.contains("source_crc");
  t.source_id = j.at(t.by_crc32 ? "source_crc" : "source_id").get<uint32_t>();
  t.projection = j.at("projection").get<std::string>();
  t.projection_id = j.at(t.by_crc32 ? "projection_crc" : "projection_id").get<uint32_t>();
  t.k = j.at("k").get<uint32_t>();
  if (j.contains("backbone")) {
    t.backbone = j["backbone"].at("file").get<std::string>();
    // "crc" in run.json files written before the key was named for what it holds (the same id).
    t.backbone_id = j["backbone"].at(j["backbone"].contains("id") ? "id" : "crc").get<uint32_t>();
  }
  return t;
}

void check_unchanged(const TransferInputs& t, const std::string& what) {
  if (t.mode == "none") return;
  // A controller run computes with its int8 backbone alone (checked below), quantised once.
  const auto id_of = [&t](const std::string& path) {
    return t.by_crc32 ? host::file_crc32(path) : host::file_content_id(path);
  };
  if (t.mode != "controller" && id_of(t.source_model) != t.source_id)
    throw std::runtime_error(what + ": the source model " + t.source_model + " changed since this run started");
  if (!t.projection.empty() && id_of(t.projection) != t.projection_id)
    throw std::runtime_error(what + ": the projection " + t.projection + " changed since this run started");
  if (!t.backbone.empty() && host::file_content_id(t.backbone) != t.backbone_id)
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

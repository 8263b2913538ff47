// Transfer inputs of a training run (SPEC section 5): the frozen source model and projection
// a run's settings name, resolved to files and pinned by checksum, so that a resumed or
// evaluated run provably sees the same frozen parts it trained with.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slowfeat/experiment/protocol.h"
#include "slowfeat/experiment/run_dir.h"
#include "slowfeat/experiment/source_features.h"
#include "slowfeat/experiment/train_config.h"

namespace sf {
namespace experiment {

struct TransferInputs {
  std::string mode = "none";
  std::string source_model;   // the model file used (a source run's best checkpoint)
  std::string projection;     // the projection file used ("" for full)
  // host::file_content_id of each file. A run.json written before the ids existed recorded
  // the CRC-32 of the source and the projection ("source_crc", "projection_crc"): read back with
  // by_crc32 set, checked by that CRC (which detects damage, not a replaced blob).
  uint32_t source_id = 0, projection_id = 0;
  bool by_crc32 = false;
  uint32_t k = 0;
  // Mode controller: the frozen int8 backbone (a cnn-int8 blob: the source's export, or the
  // run's own quantisation of a float source, RUN_DIR/backbone.sfb), pinned by content id.
  std::string backbone;
  uint32_t backbone_id = 0;
};

// A source run directory resolves to its best checkpoint by validation (RUN_DIR/evaluation.json,
// written by slowfeat evaluate); a file is taken as it is. Throws naming what is missing.
std::string resolve_source_model(const std::string& source);
// Resolves and checks the settings' files (mode "none": empty inputs).
TransferInputs resolve_transfer(const TransferSettings& settings);
// Settings with absolute paths (so a run's identity does not depend on the working directory).
TransferSettings absolute_paths(TransferSettings settings);

nlohmann::json to_json(const TransferInputs& t);
TransferInputs transfer_inputs_from_json(const nlohmann::json& j);
// Throws when the files no longer have the content ids recorded in `stored`.
void check_unchanged(const TransferInputs& stored, const std::string& what);

std::unique_ptr<SourceFeatures> make_source_features(const TransferInputs& t, uint32_t max_batch);

// Policies for the checkpoints of a training run (with its transfer features, if any).
struct RunPolicies {
  std::unique_ptr<SourceFeatures> features;
  PolicyFactory factory;
};
RunPolicies run_policies(const RunDir& dir, uint32_t batch);

}  // namespace experiment
}  // namespace sf

// libFuzzer target: the configuration JSON readers (experiment/settings.h) as `slowfeat train
// --config`, `slowfeat run --config` and run manifests use them: a JSON document applied to the
// training settings and to the experiment profile, then validated; and the same bytes as one
// `--set key=value` assignment. An accepted configuration must survive its own round trip:
// written out resolved (to_json) and read back, it gives the same settings.
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "fuzz_check.h"
#include "slowfeat/experiment/profile.h"
#include "slowfeat/experiment/settings.h"
#include "slowfeat/experiment/train_config.h"

namespace {

const char* const kName = "fuzz-input.json";

void round_trip_train(const sf::experiment::TrainConfig& c) {
  const nlohmann::json resolved = sf::experiment::to_json(c);
  sf::experiment::TrainConfig back;
  if (!sf::fuzz::accepted([&] { back = sf::experiment::train_config_from_json(resolved, "resolved"); }, "resolved"))
    sf::fuzz::fail("an accepted training configuration does not read back: " + resolved.dump());
  if (sf::experiment::to_json(back) != resolved) sf::fuzz::fail("training configuration changes in its round trip");
}

void round_trip_profile(const sf::experiment::ExperimentProfile& p) {
  const nlohmann::json resolved = sf::experiment::to_json(p);
  sf::experiment::ExperimentProfile back;
  if (!sf::fuzz::accepted([&] { back = sf::experiment::profile_from_json(resolved, "resolved"); }, "resolved"))
    sf::fuzz::fail("an accepted profile does not read back: " + resolved.dump());
  if (sf::experiment::to_json(back) != resolved) sf::fuzz::fail("profile changes in its round trip");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  {
    // One --set assignment on each table.
    sf::experiment::TrainConfig c;
    if (sf::fuzz::accepted([&] {
          sf::experiment::settings_of(c).apply_assignment(text, "--set");
          sf::experiment::validate(c, "--set");
        }, "--set"))
      round_trip_train(c);
  }
  nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) return 0;  // the program's clear "not valid JSON" error
  // A run directory's run.json is accepted as a settings file: its settings are under "config".
  if (j.is_object() && j.contains("format") && j.contains("config")) j = j["config"];
  {
    sf::experiment::TrainConfig c;
    if (sf::fuzz::accepted([&] {
          sf::experiment::settings_of(c).apply(j, kName);
          sf::experiment::validate(c, kName);
        }, kName))
      round_trip_train(c);
  }
  for (const char* profile : {"quick", "paper"}) {
    sf::experiment::ExperimentProfile p = sf::experiment::named_profile(profile);
    if (sf::fuzz::accepted([&] {
          sf::experiment::settings_of(p).apply(j, kName);
          sf::experiment::validate(p, kName);
        }, kName))
      round_trip_profile(p);
  }
  sf::fuzz::accepted([&] { (void)sf::experiment::profile_from_json(j, kName); }, kName);
  return 0;
}

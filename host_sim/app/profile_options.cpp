#include "profile_options.h"

#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "slowfeat/experiment/plan.h"
#include "slowfeat/experiment/transfer.h"
#include "slowfeat/host/files.h"
#include "slowfeat/host/net_io.h"

namespace sf {
namespace app {

void add_profile_options(CLI::App* cmd, ProfileOptions& o) {
  cmd->add_option("--profile", o.profile, "quick (every figure in <= 30 min on 2 cores) | paper (the paper's protocol)")
      ->capture_default_str();
  cmd->add_option("--config", o.config_file, "settings file (JSON, keys as --list-settings shows)");
  cmd->add_option("--set", o.sets, "override a setting: key=value (e.g. grid.configs=20,50,100)");
  cmd->add_option("--seeds", o.seeds, "training seeds per (mode, N) (= grid.seeds)")->check(CLI::Range(1u, 1000u));
  cmd->add_option("--source", o.source,
                  "trained source to transfer from: models/<name> or an evaluated run directory (= source_model, default "
                  "models/source-primary; "
                  "the profile's source stage is skipped)");
  cmd->add_option("--out", o.out, "run root directory");
  cmd->add_flag("--list-settings", o.list, "print every setting of the profile with its value and range");
}

experiment::ExperimentProfile resolve_profile(const ProfileOptions& o) {
  try {
    experiment::ExperimentProfile p = experiment::named_profile(o.profile);
    experiment::Settings s = experiment::settings_of(p);
    if (!o.config_file.empty()) {
      nlohmann::json j = read_config_file(o.config_file);
      if (j.contains("format") && j.contains("config")) j = j["config"];  // a run root's run.json
      if (j.contains("profile") && j["profile"] != o.profile)
        throw UsageError(o.config_file + " is for profile " + j["profile"].dump() + ", --profile is " + o.profile);
      s.apply(j, o.config_file);
    }
    for (const std::string& a : o.sets) s.apply_assignment(a, "--set");
    if (o.seeds) p.seeds = o.seeds;
    if (!o.source.empty()) p.source_model = o.source;
    experiment::validate(p, "settings");
    return p;
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
}

nlohmann::json read_config_file(const std::string& path) {
  const std::vector<uint8_t> bytes = host::read_file(path);
  nlohmann::json j = nlohmann::json::parse(bytes.begin(), bytes.end(), nullptr, false);
  if (j.is_discarded()) throw UsageError(path + ": not valid JSON");
  return j;
}

std::string prepare_experiment_root(const ProfileOptions& o, const experiment::ExperimentProfile& p,
                                    std::unique_ptr<experiment::RunDir>* dir) {
  if (o.out.empty()) throw UsageError("--out RUN_ROOT is required");
  const std::string root = std::filesystem::absolute(o.out).lexically_normal().string();
  // A trained source is pinned by the content id of the model it resolves to (its path may
  // differ between machines; its bits may not). Roots written before the id existed recorded a
  // CRC-32, the same for every model of one size: they are not compared. Resolved before the
  // root is created: a missing source leaves nothing behind.
  nlohmann::json source = nullptr;
  if (!p.source_model.empty()) {
    std::string model;
    try {
      model = experiment::resolve_source_model(experiment::absolute_source(p.source_model));
    } catch (const std::runtime_error& e) {
      throw UsageError(std::string("source_model (--source): ") + e.what() +
                       (p.source_model == experiment::kShippedSource || p.source_model == experiment::kShippedCompactSource
                            ? " (the profile's shipped source, resolved against the working directory: run from the "
                              "repository's root, pass --source PATH, or --set source_model= to train a source)"
                            : ""));
    }
    // k and the resources table are computed from source.network: it must be the model's.
    const nn::CnnShape have = host::read_cnn_model(model).shape, want = p.source.shape();
    if (!(have.conv1 == want.conv1 && have.conv2 == want.conv2 && have.conv3 == want.conv3 && have.hidden == want.hidden &&
          have.extra == want.extra))
      throw UsageError("source_model (--source): " + model + " is not the '" + p.source.network +
                       "' network that source.network names (hidden layer " + std::to_string(have.hidden) + " vs " +
                       std::to_string(want.hidden) + "): set source.network (and target.network) to its network");
    source = {{"model", model}, {"id", host::file_content_id(model)}};
  }
  *dir = std::make_unique<experiment::RunDir>(root);
  (*dir)->refuse_if_foreign();
  (*dir)->create_and_lock();
  const nlohmann::json config = experiment::to_json(p);
  if ((*dir)->has_manifest()) {
    const nlohmann::json stored = (*dir)->read_manifest();
    // The grid may grow or shrink (a campaign adds N = 20 and 200 to a root that ran 50 and
    // 100; each cell is its own run directory, the same job whatever the grid): every other
    // setting must match.
    nlohmann::json identity = config, stored_identity = stored["config"];
    identity.erase("grid");
    stored_identity.erase("grid");
    (*dir)->check_same_job("experiment", identity, stored_identity);
    if (!source.is_null() && stored.contains("source") && stored["source"].contains("id") &&
        stored["source"]["id"].get<uint32_t>() != source["id"].get<uint32_t>())
      throw std::runtime_error(root + " was started with another source model (id " +
                               std::to_string(stored["source"]["id"].get<uint32_t>()) + "; " +
                               source["model"].get<std::string>() + " has id " +
                               std::to_string(source["id"].get<uint32_t>()) + "): use a new --out");
    if (stored["config"].value("grid", nlohmann::json()) != config["grid"]) {
      std::printf("run root %s: grid %s -> %s (finished cells are kept)\n", root.c_str(),
                  stored["config"].value("grid", nlohmann::json()).dump().c_str(), config["grid"].dump().c_str());
      nlohmann::json extra = nlohmann::json::object();
      if (stored.contains("source")) extra["source"] = stored["source"];
      (*dir)->write_manifest("experiment", config, extra);
    }
  } else {
    (*dir)->write_manifest("experiment", config, source.is_null() ? nlohmann::json::object() : nlohmann::json{{"source", source}});
  }
  return root;
}

std::string self_program() { return std::filesystem::canonical("/proc/self/exe").string(); }

bool prepare_plan(const ProfileOptions& o, const std::string& program, PreparedPlan* out) {
  out->profile = resolve_profile(o);
  if (o.list) {
    std::printf("settings of profile %s:\n%s", out->profile.name.c_str(),
                experiment::settings_of(out->profile).describe().c_str());
    return false;
  }
  out->root = prepare_experiment_root(o, out->profile, &out->dir);
  out->jobs = experiment::plan_jobs(out->profile, out->root);
  experiment::write_plan(out->profile, out->jobs, out->root, program);
  return true;
}

}  // namespace app
}  // namespace sf

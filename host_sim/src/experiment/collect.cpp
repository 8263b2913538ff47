#include "slowfeat/experiment/collect.h"

#include <algorithm>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <vector>

#include "slowfeat/core/fpu.h"
#include "slowfeat/experiment/hidden_moments.h"
#include "slowfeat/experiment/policy.h"
#include "slowfeat/experiment/seeds.h"
#include "slowfeat/experiment/training_episodes.h"
#include "slowfeat/experiment/transfer.h"
#include "slowfeat/host/files.h"
#include "slowfeat/host/net_io.h"
#include "slowfeat/host/npy.h"
#include "slowfeat/nn/precision.h"
#include "slowfeat/sim/config_sampler.h"
#include "slowfeat/sim/env.h"

namespace sf {
namespace experiment {
namespace {

// Rows of one episode, appended in step order.
struct EpisodeRows {
  std::vector<float> hidden;
  std::vector<int32_t> action;
  std::vector<double> joints, d_goal, d_obstacle, angle, tip, goal, obstacle;
  std::vector<uint8_t> blocked;
  bool reached = false;
  size_t size() const { return action.size(); }
};

nlohmann::json settings_json(const CollectSettings& s, const std::string& model) {
  return {{"source", s.source}, {"source_model", model}, {"source_id", host::file_content_id(model)},
          {"task", s.task},     {"episodes", s.episodes}, {"epsilon", static_cast<double>(s.epsilon)},
          {"seed", s.seed},     {"batch", s.batch}};
}

// What makes two collections the same job: the source's bits and the settings, not where the
// files lie. Manifests written before source_id existed compare without it (their source_crc,
// the CRC-32 of a blob, is the same for every model of one size: no identity).
nlohmann::json identity_of(nlohmann::json config, bool with_id) {
  config.erase("source");
  config.erase("source_model");
  config.erase("source_crc");
  if (!with_id) config.erase("source_id");
  return config;
}

bool all_arrays_present(const RunDir& out) {
  for (const char* f : kCollectArrays)
    if (!out.exists(f)) return false;
  return true;
}

}  // namespace

const char* const kCollectArrays[14] = {"hidden.npy",         "lengths.npy",      "episode.npy", "step.npy",
                                        "action.npy",         "joints.npy",       "d_tip_goal.npy", "d_tip_obstacle.npy",
                                        "obstacle_angle.npy", "path_blocked.npy", "tip.npy",     "goal.npy",
                                        "obstacle.npy",       "reached.npy"};

CollectSummary collect(const CollectSettings& s, RunDir& out, host::ProgressLine* progress) {
  const sim::Task task = sim::parse_task(s.task, "task");
  if (s.episodes == 0) throw std::invalid_argument("collect: episodes must be at least 1");
  if (!(s.epsilon >= 0.0f && s.epsilon <= 1.0f)) throw std::invalid_argument("collect: epsilon must lie in [0, 1]");
  const std::string model = resolve_source_model(s.source);
  const nlohmann::json config = settings_json(s, model);
  out.create_and_lock();
  CollectSummary summary;
  nlohmann::json recorded;  // collect.json of a collection whose arrays are to be regenerated
  if (out.has_manifest()) {
    const nlohmann::json stored = out.read_manifest()["config"];
    const bool with_id = stored.contains("source_id");
    out.check_same_job("collect", identity_of(config, with_id), identity_of(stored, with_id));
    if (out.exists("collect.json")) {
      if (all_arrays_present(out)) {
        summary.already_complete = true;
        return summary;
      }
      recorded = read_json_file(out.file("collect.json"));
    }
  } else {
    out.write_manifest("collect", config);
  }
  out.remove_temporaries();
  enable_flush_to_zero();
  host::CnnModel m = host::read_cnn_model(model);
  if (m.shape.extra != 0) throw std::runtime_error(model + ": collect needs a network without transfer features");
  const uint32_t h = m.shape.hidden;
  const uint32_t batch = std::max(1u, std::min(s.batch, s.episodes));
  QNetworkPolicy policy(m.shape, std::move(m.params), batch);

  // The source's own kind of episodes: fresh configurations of its task, as in training.
  const TrainingEpisodes episodes(task, s.seed, nullptr);
  std::vector<EpisodeRows> rows_of(s.episodes);
  struct Slot {
    std::unique_ptr<sim::Env> env;
    Pcg32 explore;
    uint32_t episode = 0;
    bool done = true;
  };
  std::vector<Slot> slots(batch);
  std::vector<const uint8_t*> frames(batch);
  std::vector<const sim::Info*> infos(batch);
  std::vector<Pcg32> own(batch);
  std::vector<uint32_t> actions(batch), live(batch);
  uint32_t next = 0, finished = 0, reached = 0;
  for (;;) {
    // Start new episodes in free slots.
    for (Slot& slot : slots) {
      if (!slot.done || next >= s.episodes) continue;
      if (!slot.env) slot.env = std::make_unique<sim::Env>();
      const TrainingEpisode ep = episodes.at(next);
      slot.env->reset(ep.config, ep.env_seed);
      slot.explore = derive_generator(s.seed, Purpose::kEvalEpisode, next);
      slot.episode = next++;
      slot.done = false;
    }
    uint32_t n = 0;
    for (uint32_t j = 0; j < batch; ++j) {
      if (slots[j].done) continue;
      live[n] = j;
      frames[n] = slots[j].env->frame().data();
      infos[n] = &slots[j].env->info();
      ++n;
    }
    if (n == 0) break;
    policy.act(n, frames.data(), infos.data(), own.data(), actions.data());
    for (uint32_t i = 0; i < n; ++i) {
      Slot& slot = slots[live[i]];
      EpisodeRows& rows = rows_of[slot.episode];
      const sim::Info& info = *infos[i];
      uint32_t a = actions[i];
      if (slot.explore.uniform() < s.epsilon) a = slot.explore.below(sim::kNumActions);
      const float* hid = policy.hidden() + static_cast<size_t>(i) * m.shape.head_in();
      rows.hidden.insert(rows.hidden.end(), hid, hid + h);
      rows.action.push_back(static_cast<int32_t>(a));
      rows.joints.insert(rows.joints.end(), info.joints.begin(), info.joints.end());
      rows.d_goal.push_back(info.d_tip_goal);
      rows.d_obstacle.push_back(info.d_tip_obstacle);
      rows.angle.push_back(info.obstacle_angle);
      rows.tip.insert(rows.tip.end(), {info.tip.x, info.tip.y});
      rows.goal.insert(rows.goal.end(), {info.goal.x, info.goal.y});
      rows.obstacle.insert(rows.obstacle.end(), {info.obstacle.x, info.obstacle.y});
      rows.blocked.push_back(info.path_blocked ? 1 : 0);
      const sim::StepResult r = slot.env->step(static_cast<int>(a));
      if (r.terminated || r.truncated) {
        rows.reached = r.terminated;
        reached += r.terminated ? 1 : 0;
        slot.done = true;
        ++finished;
        if (progress) {
          char line[128];
          std::snprintf(line, sizeof(line), "collect: episode %u/%u (reached %u)", finished, s.episodes, reached);
          progress->update(line, finished == s.episodes);
        }
      }
    }
  }

  // Concatenate in episode order and write.
  EpisodeRows all;
  std::vector<int64_t> lengths;
  std::vector<int32_t> episode_of, step_of;
  std::vector<uint8_t> reached_of;
  for (uint32_t e = 0; e < s.episodes; ++e) {
    EpisodeRows& r = rows_of[e];
    lengths.push_back(static_cast<int64_t>(r.size()));
    reached_of.push_back(r.reached ? 1 : 0);
    for (size_t t = 0; t < r.size(); ++t) episode_of.push_back(static_cast<int32_t>(e)), step_of.push_back(static_cast<int32_t>(t));
    auto append = [](auto& dst, const auto& src) { dst.insert(dst.end(), src.begin(), src.end()); };
    append(all.hidden, r.hidden), append(all.action, r.action), append(all.joints, r.joints);
    append(all.d_goal, r.d_goal), append(all.d_obstacle, r.d_obstacle), append(all.angle, r.angle);
    append(all.tip, r.tip), append(all.goal, r.goal), append(all.obstacle, r.obstacle), append(all.blocked, r.blocked);
    r = EpisodeRows();
  }
  const size_t t = all.size(), e = s.episodes;
  using host::write_npy;
  write_npy<float>(out.file("hidden.npy"), {t, h}, all.hidden.data());
  write_npy<int64_t>(out.file("lengths.npy"), {e}, lengths.data());
  write_npy<int32_t>(out.file("episode.npy"), {t}, episode_of.data());
  write_npy<int32_t>(out.file("step.npy"), {t}, step_of.data());
  write_npy<int32_t>(out.file("action.npy"), {t}, all.action.data());
  write_npy<double>(out.file("joints.npy"), {t, 6}, all.joints.data());
  write_npy<double>(out.file("d_tip_goal.npy"), {t}, all.d_goal.data());
  write_npy<double>(out.file("d_tip_obstacle.npy"), {t}, all.d_obstacle.data());
  write_npy<double>(out.file("obstacle_angle.npy"), {t}, all.angle.data());
  host::write_npy(out.file("path_blocked.npy"), "|b1", {t}, all.blocked.data(), t);
  write_npy<double>(out.file("tip.npy"), {t, 2}, all.tip.data());
  write_npy<double>(out.file("goal.npy"), {t, 2}, all.goal.data());
  write_npy<double>(out.file("obstacle.npy"), {t, 2}, all.obstacle.data());
  host::write_npy(out.file("reached.npy"), "|b1", {e}, reached_of.data(), e);
  nlohmann::json crcs = nlohmann::json::object();
  for (const char* f : kCollectArrays) crcs[f] = host::file_crc32(out.file(f));
  const HiddenMoments moments = hidden_moments(all.hidden.data(), t, h);
  const std::string kernels = nn::float_kernels_isa();
  if (recorded.contains("arrays")) {
    // The record's float kernels: a manifest written before it named them was made by these.
    const std::string recorded_kernels = recorded.value("float_kernels", kernels);
    for (const char* f : kCollectArrays) {
      if (recorded["arrays"].value(f, 0u) == crcs[f].get<uint32_t>()) continue;
      std::string why;
      if (!recorded.contains("float_kernels")) {
        why = "the source model, the code or the float kernels (this build's: " + kernels +
              "; collect.json predates their record) changed since this dataset was made";
      } else if (recorded_kernels == kernels) {
        why = "the source model or the code changed since this dataset was made";
      } else if (std::string(f) != "hidden.npy") {
        why = "collect.json was made with " + recorded_kernels + " float kernels, this build's are " + kernels +
              ": a near-tie of the source's Q-values decided differently changes every later row of its episode; a build "
              "with " + recorded_kernels + " float kernels (cmake -DSLOWFEAT_NN_ARCH=..., docs/experiment.md) regenerates "
              "it bit for bit";
      } else if (!recorded.contains("hidden_moments")) {
        why = "collect.json was made with " + recorded_kernels + " float kernels, this build's are " + kernels +
              ", and it records no hidden_moments to compare them within rounding";
      } else {
        why = beyond_rounding(hidden_moments_from_json(recorded["hidden_moments"], out.file("collect.json")), moments, t);
        if (why.empty()) {
          summary.rounding_of = recorded_kernels;
          continue;
        }
        why = "it differs from the record made with " + recorded_kernels + " float kernels by more than their rounding: " + why;
      }
      std::error_code ec;
      for (const char* g : kCollectArrays) std::filesystem::remove(out.file(g), ec);
      throw std::runtime_error(out.path() + ": the regenerated " + f + " has CRC " + std::to_string(crcs[f].get<uint32_t>()) +
                               ", collect.json records " + std::to_string(recorded["arrays"].value(f, 0u)) + ": " + why +
                               " (arrays removed)");
    }
  }
  summary.rows = t;
  summary.episodes = s.episodes;
  summary.success_pct = 100.0 * reached / s.episodes;
  // A dataset equal to the record within rounding keeps the record: it names the bits the
  // projections were fitted on, and a campaign's committed manifest does not change with the
  // machine that regenerated its arrays.
  if (!summary.rounding_of.empty()) return summary;
  const nlohmann::json j = {{"rows", t},
                            {"episodes", e},
                            {"hidden_units", h},
                            {"success_pct", summary.success_pct},
                            {"source_model", model},
                            {"arrays", crcs},
                            {"float_kernels", kernels},
                            {"hidden_moments", to_json(moments)}};
  host::write_text_atomic(out.file("collect.json"), j.dump(2) + "\n");
  return summary;
}

}  // namespace experiment
}  // namespace sf

// RunDir: the directory of one job (a training run, an evaluation, a collection), shared by
// every stage. It holds a manifest (run.json: what the job is, its resolved settings, the
// code revision that made it) and the stage's files under fixed names, and it is locked
// while a process works in it, so two processes never write one run directory.
//
//   RUN_DIR/run.json                         manifest {format, version, stage, config, git_revision, ...}
//   RUN_DIR/configs/{train,validation,test}.json   the configurations the job used
//   RUN_DIR/episodes.csv                     per-episode training log
//   RUN_DIR/checkpoints/episode-NNNNNN.sfb   model checkpoints (cnn-model blobs)
//   RUN_DIR/state/resume-NNNNNN.sfb          learner + replay, for resume (the newest two)
//   RUN_DIR/train_summary.json               written when training has completed
//   RUN_DIR/evaluation.json, evaluation/     the protocol's results (slowfeat evaluate)
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sf {
namespace experiment {

struct CheckpointFile {
  uint32_t episode;
  std::string path;  // absolute or as given (RUN_DIR/checkpoints/...)
};

class RunDir {
 public:
  explicit RunDir(std::string path);
  ~RunDir();
  RunDir(const RunDir&) = delete;
  RunDir& operator=(const RunDir&) = delete;

  const std::string& path() const { return path_; }
  std::string file(const std::string& relative) const { return path_ + "/" + relative; }
  bool exists(const std::string& relative) const;

  // Creates the directory (and parents) and takes an exclusive lock on RUN_DIR/.lock for
  // the life of this object; throws naming the directory if another process holds it.
  void create_and_lock();

  bool has_manifest() const { return exists("run.json"); }
  // Throws for an existing directory that holds files but no run.json (someone else's data),
  // before any command writes into it. A leftover lock file and the temporary files of an
  // atomic write that was killed (a stage interrupted before its first run.json) do not count.
  void refuse_if_foreign() const;
  nlohmann::json read_manifest() const;
  // Writes run.json for `stage` with the resolved settings, the git revision, the slowfeat
  // version and `extra` top-level entries (e.g. the resolved transfer inputs).
  void write_manifest(const std::string& stage, const nlohmann::json& config,
                      const nlohmann::json& extra = nlohmann::json::object()) const;
  // For a directory that already holds a manifest: throws naming every differing key (and
  // suggesting a new directory) unless stage and identity match.
  void check_same_job(const std::string& stage, const nlohmann::json& identity,
                      const nlohmann::json& stored_identity) const;

  // Model checkpoints, sorted by episode.
  std::vector<CheckpointFile> checkpoints() const;
  static std::string checkpoint_name(uint32_t episode);  // "checkpoints/episode-000500.sfb"
  // Resume states, sorted by episode.
  std::vector<CheckpointFile> resume_states() const;
  static std::string resume_name(uint32_t episode);      // "state/resume-000500.sfb"
  static std::string evaluation_name(uint32_t episode);  // "evaluation/episode-000500.json" (cached results)

  // Removes leftovers of writes a kill interrupted ("*.tmp-<pid>" files).
  void remove_temporaries() const;

 private:
  std::vector<CheckpointFile> list(const std::string& sub, const std::string& prefix) const;
  std::string path_;
  int lock_fd_ = -1;
};

// The JSON document in a file; throws std::runtime_error naming the file when it cannot be
// read or is not valid JSON.
nlohmann::json read_json_file(const std::string& path);

}  // namespace experiment
}  // namespace sf

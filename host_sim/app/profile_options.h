// The options `slowfeat run` and `slowfeat plan` share: a named profile, a settings file,
// overrides, seeds; resolved to an ExperimentProfile (usage errors name the flag and key).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "slowfeat/experiment/plan.h"
#include "slowfeat/experiment/profile.h"
#include "slowfeat/experiment/run_dir.h"

namespace sf {
namespace app {

struct ProfileOptions {
  std::string profile = "quick";
  std::string config_file;
  std::vector<std::string> sets;
  uint32_t seeds = 0;  // 0: the profile's
  std::string source;  // a trained source (= source_model); "": the profile's
  std::string out;
  bool list = false;
};

void add_profile_options(CLI::App* cmd, ProfileOptions& o);
experiment::ExperimentProfile resolve_profile(const ProfileOptions& o);
// The run root of `o.out`, made absolute, checked (not someone else's directory, no other
// experiment), locked through `dir` and given its manifest.
std::string prepare_experiment_root(const ProfileOptions& o, const experiment::ExperimentProfile& p,
                                    std::unique_ptr<experiment::RunDir>* dir);
// The absolute path of the running slowfeat executable (the jobs' program).
std::string self_program();

// What `run` and `plan` share before they differ: the resolved profile, its locked run root
// and the job list, written to ROOT/plan/ with `program` in the command lines. Returns false
// after printing the settings when --list-settings was given (nothing written).
struct PreparedPlan {
  experiment::ExperimentProfile profile;
  std::unique_ptr<experiment::RunDir> dir;  // holds the root's lock while the command runs
  std::string root;
  std::vector<experiment::Job> jobs;
};
bool prepare_plan(const ProfileOptions& o, const std::string& program, PreparedPlan* out);

}  // namespace app
}  // namespace sf

// `slowfeat collect`: the activation dataset of SPEC section 4 (experiment/collect.h).
//   slowfeat collect SOURCE_RUN|MODEL --out DIR [--episodes 100] [--epsilon 0.05] [--seed S] [--task primary]
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "slowfeat/experiment/collect.h"
#include "slowfeat/nn/precision.h"

namespace sf {
namespace app {

void add_collect_command(CLI::App& app, ExitStatus&) {
  auto s = std::make_shared<experiment::CollectSettings>();
  auto out = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("collect", "Record the frozen source policy's hidden layer and high-level features");
  cmd->add_option("source", s->source, "source run directory (its best checkpoint) or model file")->required();
  cmd->add_option("--out", *out, "output directory")->required();
  cmd->add_option("--episodes", s->episodes, "episodes")->check(CLI::Range(1u, 100000u))->capture_default_str();
  cmd->add_option("--epsilon", s->epsilon, "exploration")->check(CLI::Range(0.0f, 1.0f))->capture_default_str();
  cmd->add_option("--seed", s->seed, "configurations and exploration")->capture_default_str();
  cmd->add_option("--task", s->task, "task of the episodes")->check(CLI::IsMember({"primary", "secondary"}))
      ->capture_default_str();
  cmd->callback([s, out] {
    experiment::RunDir dir(*out);
    host::ProgressLine progress(stderr);
    const experiment::CollectSummary r = experiment::collect(*s, dir, &progress);
    progress.finish();
    if (r.already_complete) {
      std::printf("collect: %s is complete; nothing to do\n", out->c_str());
      return;
    }
    std::printf("collect: %u episodes, %llu decisions (reached the goal in %.1f%%) -> %s/hidden.npy, lengths.npy, ...\n",
                r.episodes, static_cast<unsigned long long>(r.rows), r.success_pct, out->c_str());
    if (!r.rounding_of.empty())
      std::printf("collect: hidden.npy agrees with collect.json's record (%s float kernels) within their rounding, not bit for bit "
                  "(this build's: %s); the record is kept\n",
                  r.rounding_of.c_str(), nn::float_kernels_isa());
  });
}

}  // namespace app
}  // namespace sf

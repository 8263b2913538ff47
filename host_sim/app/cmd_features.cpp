// `slowfeat features fit|apply`: PCA, exact SFA and IncSFA on anyone's data (.npy in and out).
//
//   slowfeat features fit --method pca|sfa|incsfa --input X.npy --lengths L.npy -k K --out DIR
//     X: T x D float32/float64, rows of concatenated trajectories; L: trajectory lengths
//     (integers summing to T). Writes DIR/projection.sfb (blob, kind "projection"),
//     DIR/mean.npy (D, f32), DIR/matrix.npy (k x D, f32; y = matrix (x - mean)),
//     DIR/values.npy (k, f64: PCA variances or SFA delta values), DIR/features.npy (T x k, f32)
//     and DIR/fit.json (method, sizes, rank, variances, seconds).
//   slowfeat features apply --projection DIR/projection.sfb --input X.npy --out Y.npy [--fixed-point]
#include <cstdio>
#include <stdexcept>
#include <string>

#include "commands.h"
#include "slowfeat/experiment/features_stage.h"

namespace sf {
namespace app {

namespace {

void run_fit(const experiment::FeatureFitSettings& a, const std::string& out) {
  experiment::FeatureFitOutcome r;
  try {
    r = experiment::fit_features(a, out);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  std::printf("%s: D=%u k=%u T=%zu trajectories=%zu rank=%u fit %.3f s; first values:", a.method.c_str(), r.input_dim,
              r.k, r.samples, r.trajectories, r.rank, r.seconds);
  for (double v : r.values) std::printf(" %.6g", v);
  // Only IncSFA gets here: the exact fits refuse a k above the rank.
  if (r.rank < r.k)
    std::printf(
        "\n%s: the whitening kept %u directions (eigenvalue above rank_threshold x the largest), fewer "
        "than k = %u: outputs %u-%u are 0",
        a.method.c_str(), r.rank, r.k, r.rank + 1, r.k);
  std::printf("\nwrote %s/{projection.sfb,mean.npy,matrix.npy,values.npy,features.npy,fit.json}\n", out.c_str());
}

struct ApplyArgs {
  std::string projection, input, out;
  bool fixed_point = false;
};

void run_apply(const ApplyArgs& a) {
  const experiment::FeatureApplyOutcome r = experiment::apply_features(a.projection, a.input, a.out, a.fixed_point);
  if (a.fixed_point)
    std::printf("Q15 apply: max |y_q15 - y_f32| = %.3g (analytic bound %.3g), max |y| = %.3g\n", r.q15_max_error,
                r.q15_bound, r.max_abs);
  std::printf("%s projection (D=%u, k=%u) applied to %zu rows%s: wrote %s\n", r.method.c_str(), r.input_dim, r.k,
              r.rows, a.fixed_point ? " in Q15" : "", a.out.c_str());
}

}  // namespace

void add_features_command(CLI::App& app, ExitStatus&) {
  CLI::App* cmd = app.add_subcommand("features", "PCA, exact SFA and incremental SFA on .npy data");
  cmd->require_subcommand(1);

  static experiment::FeatureFitSettings fit;
  static std::string fit_out;
  CLI::App* f = cmd->add_subcommand("fit", "Fit a projection to trajectories and transform them");
  f->add_option("--method", fit.method, "pca | sfa | incsfa")->check(CLI::IsMember({"pca", "sfa", "incsfa"}))
      ->capture_default_str();
  f->add_option("--input", fit.input, "T x D float32/float64 .npy (concatenated trajectories)")->required();
  f->add_option("--lengths", fit.lengths, "1-D integer .npy of trajectory lengths (sum = T)")->required();
  f->add_option("-k", fit.k, "number of output components")->required();
  f->add_option("--out", fit_out, "output directory")->required();
  f->add_option("--rank-threshold", fit.rank_threshold,
                "pca/sfa: drop covariance directions below this fraction of the largest eigenvalue")
      ->capture_default_str();
  f->add_option("--whitening-dim", fit.whitening_dim, "incsfa: CCIPCA components (0: min(D, 2k))")->capture_default_str();
  f->add_option("--epochs", fit.epochs, "incsfa: passes over the data")->check(CLI::PositiveNumber)->capture_default_str();
  f->add_option("--eta", fit.eta, "incsfa: MCA learning rate")->capture_default_str();
  f->add_option("--gamma", fit.gamma, "incsfa: sequential-addition constant (> 4)")->capture_default_str();
  f->add_option("--seed", fit.seed, "incsfa: seed of the initial vectors")->capture_default_str();
  f->callback([] { run_fit(fit, fit_out); });

  static ApplyArgs apply;
  CLI::App* a = cmd->add_subcommand("apply", "Apply a saved projection to new data");
  a->add_option("--projection", apply.projection, "projection.sfb written by `features fit`")->required();
  a->add_option("--input", apply.input, "N x D float32/float64 .npy")->required();
  a->add_option("--out", apply.out, "output .npy (N x k float32)")->required();
  a->add_flag("--fixed-point", apply.fixed_point, "apply in Q15 (the controller's path) and report its error");
  a->callback([] { run_apply(apply); });
}

}  // namespace app
}  // namespace sf

// `slowfeat features fit|apply`: PCA, exact SFA and IncSFA on anyone's data (.npy in and out).
//
//   slowfeat features fit --method pca|sfa|incsfa --input X.npy --lengths L.npy -k K --out DIR
//     X: T x D float32/float64, rows of concatenated trajectories; L: trajectory lengths
//     (integers summing to T). Writes DIR/projection.sfb (blob, kind "projection"),
//     DIR/mean.npy (D, f32), DIR/matrix.npy (k x D, f32; y = matrix (x - mean)),
//     DIR/values.npy (k, f64: PCA variances or SFA delta values), DIR/features.npy (T x k, f32)
//     and DIR/fit.json (method, sizes, rank, variances, seconds).
//   slowfeat features apply --projection DIR/projection.sfb --input X.npy --out Y.npy [--fixed-point]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "commands.h"
#include "slowfeat/features/batch.h"
#include "slowfeat/features/incsfa.h"
#include "slowfeat/features/projection.h"
#include "slowfeat/host/feature_fit.h"
#include "slowfeat/host/files.h"
#include "slowfeat/host/npy.h"

namespace sf {
namespace app {

namespace {

struct Matrix {
  std::vector<float> data;
  size_t rows = 0, cols = 0;
};

// Reads a 2-D float32/float64 array as float32, refusing NaN/Inf with the row and column.
Matrix read_samples(const std::string& path) {
  const host::NpyArray a = host::read_npy(path);
  if (a.shape.size() != 2 || a.shape[0] == 0 || a.shape[1] == 0)
    throw std::runtime_error(path + ": expected a non-empty 2-D array (T x D), got rank " +
                             std::to_string(a.shape.size()));
  if (!a.holds<float>() && !a.holds<double>())
    throw std::runtime_error(path + ": expected float32 or float64 data, got '" + a.descr + "'");
  Matrix m;
  m.rows = a.shape[0];
  m.cols = a.shape[1];
  m.data.resize(m.rows * m.cols);
  for (size_t i = 0; i < m.data.size(); ++i)
    m.data[i] = a.holds<float>() ? a.data<float>(path)[i] : static_cast<float>(a.data<double>(path)[i]);
  host::check_finite(m.data.data(), m.rows, m.cols, path);
  return m;
}

std::vector<size_t> read_lengths(const std::string& path, size_t rows) {
  const host::NpyArray a = host::read_npy(path);
  if (a.shape.size() != 1 || a.shape[0] == 0)
    throw std::runtime_error(path + ": expected a non-empty 1-D array of trajectory lengths");
  if (a.descr.find('f') != std::string::npos || a.descr == "|b1")
    throw std::runtime_error(path + ": trajectory lengths must be integers, got '" + a.descr + "'");
  const std::vector<double> v = a.to_double(path);
  std::vector<size_t> out;
  for (size_t i = 0; i < v.size(); ++i) {
    if (!(v[i] >= 1))
      throw std::runtime_error(path + ": trajectory " + std::to_string(i) + " has length " +
                               std::to_string(static_cast<long long>(v[i])) + " (must be >= 1)");
    out.push_back(static_cast<size_t>(v[i]));
  }
  host::check_trajectory_lengths(out, rows, path);
  return out;
}

struct FitArgs {
  std::string method = "sfa";
  std::string input, lengths, out;
  uint32_t k = 0;
  double rank_threshold = 1e-10;
  uint32_t whitening_dim = 0;
  uint32_t epochs = 1;
  uint64_t seed = 1;
  float eta = 0.05f;
  float gamma = 5.0f;
};

void run_fit(const FitArgs& a) {
  const Matrix x = read_samples(a.input);
  const std::vector<size_t> lengths = read_lengths(a.lengths, x.rows);
  if (a.k == 0 || a.k > x.cols)
    throw UsageError("-k " + std::to_string(a.k) + ": must be between 1 and the input dimension " +
                     std::to_string(x.cols));
  const uint32_t d = static_cast<uint32_t>(x.cols);
  features::FitReport report;
  const auto t0 = std::chrono::steady_clock::now();
  host::OwnedProjection owned = [&] {
    if (a.method == "incsfa") {
      features::IncSfaParams p;
      p.input_dim = d;
      p.output_dim = a.k;
      p.whitening_dim = a.whitening_dim;
      p.mca_eta = a.eta;
      p.gamma = a.gamma;
      host::IncSfaLearner inc(p, a.seed, "incsfa (--whitening-dim, --eta, --gamma, -k)");
      for (uint32_t e = 0; e < a.epochs; ++e) inc.update_trajectories(x.data.data(), lengths);
      report.rank = inc.state().params().whitening_dim;
      return inc.projection();
    }
    features::FitOptions opt;
    opt.k = a.k;
    opt.rank_threshold = a.rank_threshold;
    const features::ProjectionMethod method =
        a.method == "pca" ? features::ProjectionMethod::kPca : features::ProjectionMethod::kSfa;
    return host::fit_exact(method, x.data.data(), d, lengths, opt, &report, a.method + " on " + a.input);
  }();
  const double fit_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::vector<float> y(x.rows * a.k);
  features::project_rows_gemm(owned.proj, x.data.data(), x.rows, y.data());
  // Everything is computed: only now touch the output directory.
  const std::vector<uint8_t> blob = host::projection_blob(owned.proj);
  host::make_directories(a.out);
  host::write_file_atomic(a.out + "/projection.sfb", blob.data(), blob.size());
  host::write_npy<float>(a.out + "/mean.npy", {d}, owned.proj.mean.data());
  host::write_npy<float>(a.out + "/matrix.npy", {a.k, d}, owned.proj.matrix.data());
  host::write_npy<double>(a.out + "/values.npy", {a.k}, owned.proj.values.data());
  host::write_npy<float>(a.out + "/features.npy", {x.rows, a.k}, y.data());
  char json[512];
  std::snprintf(json, sizeof(json),
                "{\n  \"method\": \"%s\",\n  \"input_dim\": %u,\n  \"k\": %u,\n  \"samples\": %zu,\n"
                "  \"trajectories\": %zu,\n  \"rank\": %u,\n  \"total_variance\": %.17g,\n"
                "  \"kept_variance\": %.17g,\n  \"fit_seconds\": %.6f\n}\n",
                a.method.c_str(), d, a.k, x.rows, lengths.size(), report.rank, report.total_variance,
                report.kept_variance, fit_seconds);
  host::write_text_atomic(a.out + "/fit.json", json);
  std::printf("%s: D=%u k=%u T=%zu trajectories=%zu rank=%u fit %.3f s; first values:", a.method.c_str(), d, a.k,
              x.rows, lengths.size(), report.rank, fit_seconds);
  for (uint32_t j = 0; j < a.k && j < 5; ++j) std::printf(" %.6g", owned.proj.values[j]);
  std::printf("\nwrote %s/{projection.sfb,mean.npy,matrix.npy,values.npy,features.npy,fit.json}\n", a.out.c_str());
}

struct ApplyArgs {
  std::string projection, input, out;
  bool fixed_point = false;
};

void run_apply(const ApplyArgs& a) {
  const host::OwnedProjection owned = host::read_projection_file(a.projection);
  const uint32_t d = owned.proj.input_dim, k = owned.proj.output_dim;
  const features::ProjectionMethod method = owned.proj.method;
  const Matrix x = read_samples(a.input);
  if (x.cols != d)
    throw std::runtime_error(a.input + ": has " + std::to_string(x.cols) + " columns but the projection expects " +
                             std::to_string(d));
  std::vector<float> y(x.rows * k);
  features::project_rows_gemm(owned.proj, x.data.data(), x.rows, y.data());
  if (a.fixed_point) {
    std::vector<uint8_t> memory(features::QuantizedProjection::arena_bytes(d, k));
    Arena arena(memory.data(), memory.size());
    features::QuantizedProjection q;
    host::check_status(q.init(owned.proj, arena), "Q15 projection");
    std::vector<float> yq(k), bound(k);
    double max_err = 0, max_bound = 0, max_abs = 0;
    for (size_t r = 0; r < x.rows; ++r) {
      q.apply(x.data.data() + r * d, yq.data());
      q.error_bound(x.data.data() + r * d, bound.data());
      for (uint32_t j = 0; j < k; ++j) {
        max_err = std::fmax(max_err, std::fabs(yq[j] - y[r * k + j]));
        max_bound = std::fmax(max_bound, bound[j]);
        max_abs = std::fmax(max_abs, std::fabs(y[r * k + j]));
        y[r * k + j] = yq[j];
      }
    }
    std::printf("Q15 apply: max |y_q15 - y_f32| = %.3g (analytic bound %.3g), max |y| = %.3g\n", max_err,
                max_bound, max_abs);
  }
  host::write_npy<float>(a.out, {x.rows, k}, y.data());
  std::printf("%s projection (D=%u, k=%u) applied to %zu rows%s: wrote %s\n", features::projection_method_name(method),
              d, k, x.rows, a.fixed_point ? " in Q15" : "", a.out.c_str());
}

}  // namespace

void add_features_command(CLI::App& app, ExitStatus&) {
  CLI::App* cmd = app.add_subcommand("features", "PCA, exact SFA and incremental SFA on .npy data");
  cmd->require_subcommand(1);

  static FitArgs fit;
  CLI::App* f = cmd->add_subcommand("fit", "Fit a projection to trajectories and transform them");
  f->add_option("--method", fit.method, "pca | sfa | incsfa")->check(CLI::IsMember({"pca", "sfa", "incsfa"}))
      ->capture_default_str();
  f->add_option("--input", fit.input, "T x D float32/float64 .npy (concatenated trajectories)")->required();
  f->add_option("--lengths", fit.lengths, "1-D integer .npy of trajectory lengths (sum = T)")->required();
  f->add_option("-k", fit.k, "number of output components")->required();
  f->add_option("--out", fit.out, "output directory")->required();
  f->add_option("--rank-threshold", fit.rank_threshold,
                "pca/sfa: drop covariance directions below this fraction of the largest eigenvalue")
      ->capture_default_str();
  f->add_option("--whitening-dim", fit.whitening_dim, "incsfa: CCIPCA components (0: min(D, 2k))")->capture_default_str();
  f->add_option("--epochs", fit.epochs, "incsfa: passes over the data")->check(CLI::PositiveNumber)->capture_default_str();
  f->add_option("--eta", fit.eta, "incsfa: MCA learning rate")->capture_default_str();
  f->add_option("--gamma", fit.gamma, "incsfa: sequential-addition constant (> 4)")->capture_default_str();
  f->add_option("--seed", fit.seed, "incsfa: seed of the initial vectors")->capture_default_str();
  f->callback([] { run_fit(fit); });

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

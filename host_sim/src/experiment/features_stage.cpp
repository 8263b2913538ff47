#include "slowfeat/experiment/features_stage.h"

#include <chrono>
#include <cmath>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "slowfeat/experiment/run_dir.h"
#include "slowfeat/features/batch.h"
#include "slowfeat/features/incsfa.h"
#include "slowfeat/features/projection.h"
#include "slowfeat/host/feature_fit.h"
#include "slowfeat/host/files.h"
#include "slowfeat/host/npy.h"

namespace sf {
namespace experiment {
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

nlohmann::json settings_json(const FeatureFitSettings& a) {
  nlohmann::json j = {{"method", a.method}, {"input", a.input}, {"lengths", a.lengths}, {"k", a.k}};
  if (a.method == "incsfa")
    j.update({{"whitening_dim", a.whitening_dim}, {"epochs", a.epochs}, {"seed", a.seed},
              {"eta", static_cast<double>(a.eta)}, {"gamma", static_cast<double>(a.gamma)}});
  else
    j["rank_threshold"] = a.rank_threshold;
  return j;
}

}  // namespace

FeatureFitOutcome fit_features(const FeatureFitSettings& a, const std::string& out_dir) {
  if (a.method != "pca" && a.method != "sfa" && a.method != "incsfa")
    throw std::invalid_argument("--method: unknown method '" + a.method + "' (pca, sfa, incsfa)");
  RunDir out(out_dir);
  out.refuse_if_foreign();
  const Matrix x = read_samples(a.input);
  const std::vector<size_t> lengths = read_lengths(a.lengths, x.rows);
  if (a.k == 0 || a.k > x.cols)
    throw std::invalid_argument("-k " + std::to_string(a.k) + ": must be between 1 and the input dimension " +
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
      // The whitening rank the spectrum left (IncSfa::whitening_rank), not the components
      // allotted (whitening_dim): outputs beyond it are 0.
      report.rank = inc.state().whitening_rank();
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
  const std::vector<uint8_t> blob = host::projection_blob(owned.proj);
  // Everything is computed: only now touch the output directory.
  out.create_and_lock();
  const nlohmann::json config = settings_json(a);
  if (out.has_manifest())
    out.check_same_job("fit", config, out.read_manifest()["config"]);
  else
    out.write_manifest("fit", config);
  host::write_file_atomic(out.file("projection.sfb"), blob.data(), blob.size());
  host::write_npy<float>(out.file("mean.npy"), {d}, owned.proj.mean.data());
  host::write_npy<float>(out.file("matrix.npy"), {a.k, d}, owned.proj.matrix.data());
  host::write_npy<double>(out.file("values.npy"), {a.k}, owned.proj.values.data());
  host::write_npy<float>(out.file("features.npy"), {x.rows, a.k}, y.data());
  const nlohmann::json fit = {{"method", a.method},          {"input_dim", d},
                              {"k", a.k},                    {"samples", x.rows},
                              {"trajectories", lengths.size()}, {"rank", report.rank},
                              {"total_variance", report.total_variance}, {"kept_variance", report.kept_variance},
                              {"fit_seconds", fit_seconds}};
  host::write_text_atomic(out.file("fit.json"), fit.dump(2) + "\n");
  FeatureFitOutcome r;
  r.input_dim = d;
  r.k = a.k;
  r.rank = report.rank;
  r.samples = x.rows;
  r.trajectories = lengths.size();
  r.seconds = fit_seconds;
  for (uint32_t j = 0; j < a.k && j < 5; ++j) r.values.push_back(owned.proj.values[j]);
  return r;
}

FeatureApplyOutcome apply_features(const std::string& projection, const std::string& input_npy,
                                   const std::string& out_npy, bool fixed_point) {
  const host::OwnedProjection owned = host::read_projection_file(projection);
  const uint32_t d = owned.proj.input_dim, k = owned.proj.output_dim;
  const Matrix x = read_samples(input_npy);
  if (x.cols != d)
    throw std::runtime_error(input_npy + ": has " + std::to_string(x.cols) + " columns but the projection expects " +
                             std::to_string(d));
  FeatureApplyOutcome r;
  r.method = features::projection_method_name(owned.proj.method);
  r.input_dim = d;
  r.k = k;
  r.rows = x.rows;
  std::vector<float> y(x.rows * k);
  features::project_rows_gemm(owned.proj, x.data.data(), x.rows, y.data());
  if (fixed_point) {
    std::vector<uint8_t> memory(features::QuantizedProjection::arena_bytes(d, k));
    Arena arena(memory.data(), memory.size());
    features::QuantizedProjection q;
    host::check_status(q.init(owned.proj, arena), "Q15 projection");
    std::vector<float> yq(k), bound(k);
    for (size_t row = 0; row < x.rows; ++row) {
      q.apply(x.data.data() + row * d, yq.data());
      q.error_bound(x.data.data() + row * d, bound.data());
      for (uint32_t j = 0; j < k; ++j) {
        r.q15_max_error = std::fmax(r.q15_max_error, std::fabs(yq[j] - y[row * k + j]));
        r.q15_bound = std::fmax(r.q15_bound, bound[j]);
        r.max_abs = std::fmax(r.max_abs, std::fabs(y[row * k + j]));
        y[row * k + j] = yq[j];
      }
    }
  }
  host::write_npy<float>(out_npy, {x.rows, k}, y.data());
  return r;
}

}  // namespace experiment
}  // namespace sf

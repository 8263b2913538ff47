// slowfeat.features: exact PCA and SFA of trajectories, IncSFA, and the projections they
// produce, computed by the same host code as `slowfeat features fit` (host/feature_fit.h).
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "bindings.h"
#include "slowfeat/features/batch.h"
#include "slowfeat/host/feature_fit.h"

namespace sf {
namespace py_bind {

namespace {

class Projection {
 public:
  explicit Projection(host::OwnedProjection owned, std::optional<features::FitReport> report = std::nullopt)
      : owned_(std::move(owned)), report_(report) {}

  const features::Projection& get() const { return owned_.proj; }
  py::object report() const {
    if (!report_) return py::none();
    py::dict d;
    d["rank"] = report_->rank;
    d["total_variance"] = report_->total_variance;
    d["kept_variance"] = report_->kept_variance;
    return std::move(d);
  }

  py::array transform(const py::handle& x) const {
    const py::array_t<float, py::array::c_style> rows = float_rows(x, "Projection.transform: X");
    const features::Projection& p = get();
    if (static_cast<uint32_t>(rows.shape(1)) != p.input_dim)
      throw py::value_error("Projection.transform: X has " + std::to_string(rows.shape(1)) +
                            " columns, the projection takes " + std::to_string(p.input_dim));
    const size_t n = static_cast<size_t>(rows.shape(0));
    py::array_t<float> y({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(p.output_dim)});
    const float* in = rows.data();
    float* out = y.mutable_data();
    {
      const py::gil_scoped_release nogil;
      host::check_finite(in, n, p.input_dim, "Projection.transform: X");
      features::project_rows_gemm(p, in, n, out);
    }
    return std::move(y);
  }

 private:
  host::OwnedProjection owned_;
  std::optional<features::FitReport> report_;
};

// Trajectory lengths from None (one trajectory of all rows) or a 1-D sequence of integers.
std::vector<size_t> lengths_argument(const py::handle& lengths, size_t rows, const std::string& what) {
  if (lengths.is_none()) return {rows};
  const py::array a = py::array::ensure(lengths);
  if (!a || (a.dtype().kind() != 'i' && a.dtype().kind() != 'u'))
    throw py::type_error(what + ": lengths must be integers" + (a ? ", got " + describe(a) : std::string()));
  if (a.ndim() != 1) throw py::value_error(what + ": lengths must be 1-D, got " + describe(a));
  const py::array_t<int64_t, py::array::forcecast> values(a);
  std::vector<size_t> out;
  for (py::ssize_t i = 0; i < values.size(); ++i) {
    const int64_t v = values.at(i);
    if (v < 1)
      throw py::value_error(what + ": trajectory " + std::to_string(i) + " has length " + std::to_string(v) +
                            " (must be >= 1)");
    out.push_back(static_cast<size_t>(v));
  }
  host::check_trajectory_lengths(out, rows, what + ": lengths");
  return out;
}

Projection fit(features::ProjectionMethod method, const py::handle& x, uint32_t k, const py::handle& lengths,
               double rank_threshold, const std::string& name) {
  const py::array_t<float, py::array::c_style> rows = float_rows(x, name + ": X");
  const size_t n = static_cast<size_t>(rows.shape(0));
  const uint32_t d = static_cast<uint32_t>(rows.shape(1));
  const std::vector<size_t> traj = lengths_argument(lengths, n, name);
  features::FitOptions options;
  options.k = k;
  options.rank_threshold = rank_threshold;
  features::FitReport report;
  std::unique_ptr<host::OwnedProjection> owned;
  {
    const py::gil_scoped_release nogil;
    host::check_finite(rows.data(), n, d, name + ": X");
    owned = std::make_unique<host::OwnedProjection>(host::fit_exact(method, rows.data(), d, traj, options, &report, name));
  }
  return Projection(std::move(*owned), report);
}

class IncSfa {
 public:
  IncSfa(const features::IncSfaParams& params, uint64_t seed)
      : learner_(params, seed, "IncSFA(input_dim, k, whitening_dim, eta, gamma, amnesic_*, init_scale, delta_rate, "
                               "deflation_step)") {}

  void update(const py::handle& batch, const py::handle& lengths) {
    const py::array_t<float, py::array::c_style> rows = float_rows(batch, "IncSFA.update: batch");
    const uint32_t d = learner_.state().params().input_dim;
    if (static_cast<uint32_t>(rows.shape(1)) != d)
      throw py::value_error("IncSFA.update: batch has " + std::to_string(rows.shape(1)) + " columns, input_dim is " +
                            std::to_string(d));
    const size_t n = static_cast<size_t>(rows.shape(0));
    const bool whole_trajectories = !lengths.is_none();
    const std::vector<size_t> traj = lengths_argument(lengths, n, "IncSFA.update");
    const ExclusiveUse use(busy_, "IncSFA.update");
    const py::gil_scoped_release nogil;
    if (whole_trajectories) {
      learner_.update_trajectories(rows.data(), traj);
    } else {
      learner_.update_rows(rows.data(), n);
    }
  }

  void end_trajectory() {
    const ExclusiveUse use(busy_, "IncSFA.end_trajectory");
    learner_.end_trajectory();
  }

  Projection projection() {
    const ExclusiveUse use(busy_, "IncSFA.projection");
    return Projection(learner_.projection());
  }

  const features::IncSfa& state() const { return learner_.state(); }

 private:
  host::IncSfaLearner learner_;
  std::atomic<bool> busy_{false};
};

template <typename T>
py::array copy_of(const T* data, size_t n) {
  py::array_t<T> a(static_cast<py::ssize_t>(n));
  std::copy(data, data + n, a.mutable_data());
  return std::move(a);
}

}  // namespace

void bind_features(py::module_& m) {
  py::class_<Projection>(m, "Projection", R"(An affine map y = matrix (x - mean): k outputs from D inputs.

mean (D,), matrix (k, D) and values (k,) (PCA variances, SFA/IncSFA delta values, slowest
first) are read-only views of the projection's own memory (no copy).)")
      .def_property_readonly("method", [](const Projection& p) { return features::projection_method_name(p.get().method); })
      .def_property_readonly("input_dim", [](const Projection& p) { return p.get().input_dim; })
      .def_property_readonly("output_dim", [](const Projection& p) { return p.get().output_dim; })
      .def_property_readonly("mean", [](py::object self) {
        const features::Projection& p = self.cast<const Projection&>().get();
        return readonly_view(p.mean.data(), {static_cast<py::ssize_t>(p.input_dim)}, self);
      })
      .def_property_readonly("matrix", [](py::object self) {
        const features::Projection& p = self.cast<const Projection&>().get();
        return readonly_view(p.matrix.data(), {static_cast<py::ssize_t>(p.output_dim), static_cast<py::ssize_t>(p.input_dim)},
                             self);
      })
      .def_property_readonly("values", [](py::object self) {
        const features::Projection& p = self.cast<const Projection&>().get();
        return readonly_view(p.values.data(), {static_cast<py::ssize_t>(p.output_dim)}, self);
      })
      .def_property_readonly("report", &Projection::report,
                             "Of a fit: {'rank', 'total_variance', 'kept_variance'}; None otherwise.")
      .def("transform", &Projection::transform, py::arg("X"),
           "Y = (X - mean) matrix^T for X (T, D) float32/float64 -> (T, k) float32 (float32 C-contiguous X is read in place).")
      .def("save", [](const Projection& p, const py::object& path) {
        host::write_projection_file(py::str(py::module_::import("os").attr("fspath")(path)).cast<std::string>(), p.get());
      }, py::arg("path"), "Writes the projection file (the blob `slowfeat features fit` writes as projection.sfb).")
      .def_static("load", [](const py::object& path) {
        return Projection(host::read_projection_file(py::str(py::module_::import("os").attr("fspath")(path)).cast<std::string>()));
      }, py::arg("path"), "Reads a projection file.")
      .def("__repr__", [](const Projection& p) {
        return std::string("Projection(method='") + features::projection_method_name(p.get().method) +
               "', input_dim=" + std::to_string(p.get().input_dim) + ", output_dim=" + std::to_string(p.get().output_dim) + ")";
      });

  const features::FitOptions fit_defaults;
  m.def("fit_pca", [](const py::handle& x, uint32_t k, const py::handle& lengths, double rank_threshold) {
          return fit(features::ProjectionMethod::kPca, x, k, lengths, rank_threshold, "fit_pca");
        }, py::arg("X"), py::arg("k"), py::arg("lengths") = py::none(), py::arg("rank_threshold") = fit_defaults.rank_threshold,
        "Exact PCA of trajectories X (T, D), lengths summing to T (None: one trajectory) -> Projection.");
  m.def("fit_sfa", [](const py::handle& x, uint32_t k, const py::handle& lengths, double rank_threshold) {
          return fit(features::ProjectionMethod::kSfa, x, k, lengths, rank_threshold, "fit_sfa");
        }, py::arg("X"), py::arg("k"), py::arg("lengths") = py::none(), py::arg("rank_threshold") = fit_defaults.rank_threshold,
        "Exact linear SFA of trajectories X (T, D): no time derivative crosses a trajectory end -> Projection.");

  const features::IncSfaParams d;
  py::class_<IncSfa>(m, "IncSFA", R"(Incremental SFA (CCIPCA whitening + minor components), fixed memory.

update(batch) continues the current trajectory; update(batch, lengths) feeds whole
trajectories, each ended after its last row. The initial vectors come from Pcg32(seed).)")
      .def(py::init([](uint32_t input_dim, uint32_t k, uint32_t whitening_dim, float eta, float gamma, uint64_t seed,
                       float n1, float n2, float am, float ac, float init_scale, float delta_rate, float deflation_step) {
             features::IncSfaParams p;
             p.input_dim = input_dim;
             p.output_dim = k;
             p.whitening_dim = whitening_dim;
             p.mca_eta = eta;
             p.gamma = gamma;
             p.amnesic_n1 = n1;
             p.amnesic_n2 = n2;
             p.amnesic_m = am;
             p.amnesic_c = ac;
             p.init_scale = init_scale;
             p.delta_rate = delta_rate;
             p.deflation_step = deflation_step;
             return std::make_unique<IncSfa>(p, seed);
           }),
           py::arg("input_dim"), py::arg("k"), py::arg("whitening_dim") = d.whitening_dim, py::arg("eta") = d.mca_eta,
           py::arg("gamma") = d.gamma, py::arg("seed") = 1, py::arg("amnesic_n1") = d.amnesic_n1,
           py::arg("amnesic_n2") = d.amnesic_n2, py::arg("amnesic_m") = d.amnesic_m, py::arg("amnesic_c") = d.amnesic_c,
           py::arg("init_scale") = d.init_scale, py::arg("delta_rate") = d.delta_rate,
           py::arg("deflation_step") = d.deflation_step)
      .def("update", &IncSfa::update, py::arg("batch"), py::arg("lengths") = py::none(),
           "Rows of batch (T, D), one update each; a batch with a non-finite value changes nothing.")
      .def("end_trajectory", &IncSfa::end_trajectory, "The next row starts a new trajectory.")
      .def("projection", &IncSfa::projection, "The current map as a Projection (a copy).")
      .def("transform", [](IncSfa& inc, const py::handle& x) { return inc.projection().transform(x); }, py::arg("X"),
           "projection().transform(X).")
      .def_property_readonly("input_dim", [](const IncSfa& i) { return i.state().params().input_dim; })
      .def_property_readonly("output_dim", [](const IncSfa& i) { return i.state().params().output_dim; })
      .def_property_readonly("whitening_dim", [](const IncSfa& i) { return i.state().params().whitening_dim; })
      .def_property_readonly("samples", [](const IncSfa& i) { return i.state().samples(); })
      .def_property_readonly("derivative_updates", [](const IncSfa& i) { return i.state().derivative_updates(); })
      .def_property_readonly("deltas", [](const IncSfa& i) {
        return copy_of(i.state().deltas(), i.state().params().output_dim);
      }, "Running slowness estimates (k,), a copy.")
      .def_property_readonly("pca_eigenvalues", [](const IncSfa& i) {
        return copy_of(i.state().pca_eigenvalues(), i.state().params().whitening_dim);
      }, "CCIPCA eigenvalue estimates (whitening_dim,), a copy.");
}

}  // namespace py_bind
}  // namespace sf

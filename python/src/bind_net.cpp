// slowfeat.QNetwork: the Q-network's forward pass on frames, for weights trained in PyTorch
// (state_dict .npy files) or by slowfeat (model or checkpoint files), through the same code
// as `slowfeat net forward` (host/net_forward.h).
#include <memory>
#include <string>
#include <vector>

#include "bindings.h"
#include "slowfeat/host/net_forward.h"
#include "slowfeat/host/net_io.h"

namespace sf {
namespace py_bind {

namespace {

class QNetwork {
 public:
  explicit QNetwork(host::CnnModel model) : model_(std::move(model)), runner_(model_) {}
  QNetwork(const QNetwork&) = delete;
  QNetwork& operator=(const QNetwork&) = delete;

  py::tuple forward(const py::handle& frames_in, const py::handle& features_in) {
    const nn::CnnShape& s = model_.shape;
    if (!py::isinstance<py::array>(frames_in)) throw py::type_error("QNetwork.forward: frames must be a numpy uint8 array");
    const py::array raw = py::reinterpret_borrow<py::array>(frames_in);
    const std::string expected = std::to_string(s.in_size) + ", " + std::to_string(s.in_size) + ", " +
                                 std::to_string(s.in_channels);
    if (raw.dtype().kind() != 'u' || raw.itemsize() != 1)
      throw py::type_error("QNetwork.forward: frames must be uint8 pixels, got " + describe(raw));
    const bool single = raw.ndim() == 3;
    if ((raw.ndim() != 3 && raw.ndim() != 4) || raw.shape(raw.ndim() - 3) != s.in_size ||
        raw.shape(raw.ndim() - 2) != s.in_size || raw.shape(raw.ndim() - 1) != s.in_channels)
      throw py::value_error("QNetwork.forward: frames must be (N, " + expected + ") or (" + expected + "), got " +
                            describe(raw));
    const size_t n = single ? 1 : static_cast<size_t>(raw.shape(0));
    const auto frames = py::array_t<uint8_t, py::array::c_style | py::array::forcecast>::ensure(raw);
    py::array_t<float, py::array::c_style> features;
    if (s.extra > 0) {
      if (features_in.is_none())
        throw py::value_error("QNetwork.forward: the network takes " + std::to_string(s.extra) +
                              " external features: pass features (N, " + std::to_string(s.extra) + ")");
      features = float_rows(features_in, "QNetwork.forward: features");
      if (static_cast<size_t>(features.shape(0)) != n || static_cast<uint32_t>(features.shape(1)) != s.extra)
        throw py::value_error("QNetwork.forward: features must be (" + std::to_string(n) + ", " +
                              std::to_string(s.extra) + "), got " + describe(features));
    } else if (!features_in.is_none()) {
      throw py::value_error("QNetwork.forward: the network takes no external features");
    }
    auto shape = [&](uint32_t width) {
      return single ? std::vector<py::ssize_t>{width} : std::vector<py::ssize_t>{static_cast<py::ssize_t>(n), width};
    };
    py::array_t<float> q(shape(s.actions)), hidden(shape(s.hidden));
    const uint8_t* in = frames.data();
    const float* extra = s.extra > 0 ? features.data() : nullptr;
    float* q_out = q.mutable_data();
    float* h_out = hidden.mutable_data();
    const ExclusiveUse use(busy_, "QNetwork.forward");
    {
      const py::gil_scoped_release nogil;
      runner_.forward(in, n, extra, q_out, h_out);
    }
    return py::make_tuple(q, hidden);
  }

  const nn::CnnShape& shape() const { return model_.shape; }

  py::dict state_dict() const {
    py::dict out;
    for (int t = 0; t < nn::CnnShape::kTensors; ++t) {
      const Shape ts = model_.shape.tensor_shape(t);
      std::vector<py::ssize_t> dims(ts.dims, ts.dims + ts.rank);
      py::array_t<float> a(dims);
      const float* src = model_.params.data() + model_.shape.tensor_offset(t);
      std::copy(src, src + model_.shape.tensor_count(t), a.mutable_data());
      out[nn::cnn_tensor_name(t)] = a;
    }
    return out;
  }

 private:
  host::CnnModel model_;
  host::CnnRunner runner_;
  std::atomic<bool> busy_{false};
};

}  // namespace

void bind_net(py::module_& m) {
  py::class_<QNetwork>(m, "QNetwork", R"(The Q-network (paper or compact shape, with k external features or none).

QNetwork.load(path): a directory of PyTorch state_dict tensors as .npy (0.weight.npy ... 9.bias.npy),
or a slowfeat model / learner checkpoint file. forward(frames) -> (q, hidden).)")
      .def_static("load", [](const py::object& path) {
        const std::string p = py::str(py::module_::import("os").attr("fspath")(path)).cast<std::string>();
        return std::make_unique<QNetwork>(host::load_cnn_weights(p));
      }, py::arg("path"))
      .def("forward", &QNetwork::forward, py::arg("frames"), py::arg("features") = py::none(),
           "frames uint8 (N, 64, 64, 3) or (64, 64, 3) (read in place when C-contiguous), features float32 (N, k) "
           "for a network with k > 0 -> (q (N, actions), hidden (N, hidden)) float32, the hidden layer after ReLU.")
      .def("state_dict", &QNetwork::state_dict, "The ten tensors under PyTorch's state_dict names (copies).")
      .def_property_readonly("shape", [](const QNetwork& net) {
        const nn::CnnShape& s = net.shape();
        py::dict d;
        d["in_channels"] = s.in_channels;
        d["in_size"] = s.in_size;
        d["conv1"] = s.conv1;
        d["conv2"] = s.conv2;
        d["conv3"] = s.conv3;
        d["hidden"] = s.hidden;
        d["extra"] = s.extra;
        d["actions"] = s.actions;
        return d;
      })
      .def_property_readonly("param_count", [](const QNetwork& net) { return net.shape().param_count(); })
      .def_property_readonly("num_actions", [](const QNetwork& net) { return net.shape().actions; })
      .def_property_readonly("hidden_size", [](const QNetwork& net) { return net.shape().hidden; })
      .def_property_readonly("extra_features", [](const QNetwork& net) { return net.shape().extra; });
}

}  // namespace py_bind
}  // namespace sf

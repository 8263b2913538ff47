// slowfeat._native: the compiled half of the Python package `slowfeat` (python/slowfeat/).
#include <atomic>
#include <stdexcept>
#include <string>

#include "bindings.h"

namespace sf {
namespace py_bind {

ExclusiveUse::ExclusiveUse(std::atomic<bool>& flag, const char* what) : flag_(flag) {
  if (flag_.exchange(true, std::memory_order_acquire))
    throw std::runtime_error(std::string(what) + ": the object is in use by another thread");
}

std::string describe(const py::array& a) {
  std::string s = py::str(a.dtype()).cast<std::string>() + " (";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

py::array_t<float, py::array::c_style> float_rows(const py::handle& x, const std::string& what) {
  if (!py::isinstance<py::array>(x)) throw py::type_error(what + ": expected a numpy array, got " +
                                                          py::str(py::type::of(x)).cast<std::string>());
  const py::array a = py::reinterpret_borrow<py::array>(x);
  if (a.dtype().kind() != 'f' || (a.itemsize() != 4 && a.itemsize() != 8))
    throw py::type_error(what + ": expected float32 or float64 values, got " + describe(a));
  if (a.ndim() != 2 || a.shape(0) == 0 || a.shape(1) == 0)
    throw py::value_error(what + ": expected a non-empty 2-D array (rows, D), got " + describe(a));
  // Same object if it is float32 and C-contiguous; float64 is rounded to float32 as the
  // `slowfeat` program does with float64 .npy input.
  return py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(a);
}

}  // namespace py_bind
}  // namespace sf

PYBIND11_MODULE(_native, m) {
  m.doc() = "slowfeat's compiled core; import the package `slowfeat` instead";
  m.attr("__version__") = SLOWFEAT_VERSION;
  sf::py_bind::bind_twin(m);
  pybind11::module_ features = m.def_submodule("features", "PCA, exact SFA and incremental SFA");
  sf::py_bind::bind_features(features);
  sf::py_bind::bind_net(m);
}

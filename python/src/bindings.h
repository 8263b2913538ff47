// Shared pieces of the Python module `slowfeat._native` (python/slowfeat/ is the package):
// one bind_* function per part, and the helpers every part uses. The bindings only convert
// (Python objects <-> the C++ types) and hold the GIL rules; all computing happens in the
// host libraries the `slowfeat` program uses too.
#pragma once

#include <atomic>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

namespace sf {
namespace py_bind {

namespace py = pybind11;

void bind_twin(py::module_& m);      // TwinEnv, TwinVecEnv, configurations
void bind_features(py::module_& m);  // slowfeat.features: PCA, SFA, IncSFA, projections
void bind_net(py::module_& m);       // QNetwork

// One call at a time per object: long calls run without the GIL, so two Python threads could
// otherwise be inside the same C++ object at once. Throws RuntimeError naming `what`.
class ExclusiveUse {
 public:
  ExclusiveUse(std::atomic<bool>& flag, const char* what);
  ~ExclusiveUse() { flag_.store(false, std::memory_order_release); }
  ExclusiveUse(const ExclusiveUse&) = delete;
  ExclusiveUse& operator=(const ExclusiveUse&) = delete;

 private:
  std::atomic<bool>& flag_;
};

// A read-only numpy view of `count` elements at `data` (shape given), kept alive by `owner`.
template <typename T>
py::array readonly_view(const T* data, std::vector<py::ssize_t> shape, py::handle owner) {
  py::array a(py::dtype::of<T>(), std::move(shape), {}, data, owner);
  a.attr("setflags")(py::arg("write") = false);
  return a;
}

// The numpy dtype and shape of an array as text, for error messages: "float64 (3, 4)".
std::string describe(const py::array& a);

// A C-contiguous float32 array from a 2-D float32/float64 array (the same object when it
// already is one: no copy). TypeError/ValueError name `what`.
py::array_t<float, py::array::c_style> float_rows(const py::handle& x, const std::string& what);

}  // namespace py_bind
}  // namespace sf

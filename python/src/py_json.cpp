#include "py_json.h"

#include <cstdint>

namespace sf {
namespace py_bind {

namespace py = pybind11;
using nlohmann::json;

py::object json_to_python(const json& v) {
  switch (v.type()) {
    case json::value_t::null: return py::none();
    case json::value_t::boolean: return py::bool_(v.get<bool>());
    case json::value_t::number_integer: return py::int_(v.get<int64_t>());
    case json::value_t::number_unsigned: return py::int_(v.get<uint64_t>());
    case json::value_t::number_float: return py::float_(v.get<double>());
    case json::value_t::string: return py::str(v.get<std::string>());
    case json::value_t::array: {
      py::list out;
      for (const json& item : v) out.append(json_to_python(item));
      return std::move(out);
    }
    case json::value_t::object: {
      py::dict out;
      for (auto it = v.begin(); it != v.end(); ++it) out[py::str(it.key())] = json_to_python(it.value());
      return std::move(out);
    }
    default: throw py::type_error("JSON value of an unsupported type");
  }
}

json python_to_json(const py::handle& v, const std::string& what) {
  if (v.is_none()) return nullptr;
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>();
  if (py::isinstance<py::int_>(v)) {
    // Python ints are unbounded; JSON here holds int64 or uint64.
    const py::int_ i = py::reinterpret_borrow<py::int_>(v);
    if (py::bool_(i.attr("__lt__")(0))) {
      try {
        return i.cast<int64_t>();
      } catch (const py::cast_error&) {
      }
    } else {
      try {
        return i.cast<uint64_t>();
      } catch (const py::cast_error&) {
      }
    }
    throw py::type_error(what + ": integer " + py::str(v).cast<std::string>() + " does not fit in 64 bits");
  }
  if (py::isinstance<py::float_>(v)) return v.cast<double>();
  if (py::isinstance<py::str>(v)) return v.cast<std::string>();
  if (py::isinstance<py::dict>(v)) {
    json out = json::object();
    for (const auto& kv : py::reinterpret_borrow<py::dict>(v)) {
      if (!py::isinstance<py::str>(kv.first))
        throw py::type_error(what + ": dictionary keys must be strings, got " + py::repr(kv.first).cast<std::string>());
      const std::string key = kv.first.cast<std::string>();
      out[key] = python_to_json(kv.second, what + "." + key);
    }
    return out;
  }
  if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    json out = json::array();
    size_t i = 0;
    for (const py::handle item : v) {
      out.push_back(python_to_json(item, what + "[" + std::to_string(i) + "]"));
      ++i;
    }
    return out;
  }
  // numpy arrays and scalars: their Python values (np.float64 is a float already).
  if (py::hasattr(v, "tolist") && py::hasattr(v, "dtype")) return python_to_json(v.attr("tolist")(), what);
  throw py::type_error(what + ": " + py::str(py::type::of(v)).cast<std::string>() + " is not JSON-compatible");
}

}  // namespace py_bind
}  // namespace sf

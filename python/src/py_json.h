// JSON values <-> Python objects (dict, list, str, int, float, bool, None), for the
// configurations, which Python sees as the JSON-compatible dicts of their files.
#pragma once

#include <string>

#include <nlohmann/json.hpp>
#include <pybind11/pybind11.h>

namespace sf {
namespace py_bind {

pybind11::object json_to_python(const nlohmann::json& value);
// TypeError naming `what` (and the key or index inside it) for anything JSON cannot hold.
nlohmann::json python_to_json(const pybind11::handle& value, const std::string& what);

}  // namespace py_bind
}  // namespace sf

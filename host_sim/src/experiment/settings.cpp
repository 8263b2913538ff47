#include "slowfeat/experiment/settings.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

namespace sf {
namespace experiment {
namespace {

// Settings nest a few levels (source.dqn.lr); a limit keeps a hostile or broken file from
// recursing until the stack overflows.
constexpr int kMaxSettingsDepth = 32;

void flatten_into(const nlohmann::json& v, const std::string& prefix,
                  std::vector<std::pair<std::string, nlohmann::json>>* out, int depth = 0) {
  if (v.is_object() && !v.empty()) {
    if (depth >= kMaxSettingsDepth)
      throw std::invalid_argument("settings nest deeper than " + std::to_string(kMaxSettingsDepth) + " levels at '" +
                                  prefix.substr(0, 200) + "'");
    for (auto it = v.begin(); it != v.end(); ++it)
      flatten_into(it.value(), prefix.empty() ? it.key() : prefix + "." + it.key(), out, depth + 1);
  } else {
    out->emplace_back(prefix, v);
  }
}

// Integer fields of any unsigned width share one checker.
template <typename T>
void set_integer(T* field, uint64_t min, uint64_t max, const std::string& key, const nlohmann::json& v,
                 const std::string& what) {
  const std::string range = std::to_string(min) + ".." + std::to_string(max);
  if (!v.is_number_integer() || (!v.is_number_unsigned() && v.get<int64_t>() < 0))
    throw std::invalid_argument(what + ": " + key + " must be an integer in " + range + ", not " + v.dump());
  const uint64_t x = v.get<uint64_t>();
  if (x < min || x > max) throw std::invalid_argument(what + ": " + key + " = " + v.dump() + " is outside " + range);
  *field = static_cast<T>(x);
}

// The shortest decimal that reads back as the same float (0.001f -> 0.001, not
// 0.0010000000474974513), so that resolved settings files stay readable and exact.
double shortest_decimal(float x) {
  char buf[32];
  for (int digits = 1; digits <= 9; ++digits) {
    std::snprintf(buf, sizeof(buf), "%.*g", digits, static_cast<double>(x));
    if (std::strtof(buf, nullptr) == x) break;
  }
  return std::strtod(buf, nullptr);
}

}  // namespace

void Settings::add(const std::string& key, uint32_t* field, uint64_t min, uint64_t max, const std::string& doc) {
  fields_.push_back({key, doc, "integer " + std::to_string(min) + ".." + std::to_string(max),
                     [=](const nlohmann::json& v, const std::string& what) { set_integer(field, min, max, key, v, what); },
                     [=] { return nlohmann::json(*field); }});
}

void Settings::add(const std::string& key, uint64_t* field, uint64_t min, uint64_t max, const std::string& doc) {
  fields_.push_back({key, doc, "integer " + std::to_string(min) + ".." + std::to_string(max),
                     [=](const nlohmann::json& v, const std::string& what) { set_integer(field, min, max, key, v, what); },
                     [=] { return nlohmann::json(*field); }});
}

void Settings::add(const std::string& key, float* field, double min, double max, const std::string& doc) {
  std::ostringstream range;
  range << "number " << min << ".." << max;
  fields_.push_back({key, doc, range.str(),
                     [=](const nlohmann::json& v, const std::string& what) {
                       if (!v.is_number())
                         throw std::invalid_argument(what + ": " + key + " must be a number, not " + v.dump());
                       const double x = v.get<double>();
                       if (!std::isfinite(x) || x < min || x > max) {
                         std::ostringstream m;
                         m << what << ": " << key << " = " << v.dump() << " is outside " << min << ".." << max;
                         throw std::invalid_argument(m.str());
                       }
                       *field = static_cast<float>(x);
                     },
                     [=] { return nlohmann::json(shortest_decimal(*field)); }});
}

void Settings::add(const std::string& key, bool* field, const std::string& doc) {
  fields_.push_back({key, doc, "true | false",
                     [=](const nlohmann::json& v, const std::string& what) {
                       if (!v.is_boolean())
                         throw std::invalid_argument(what + ": " + key + " must be true or false, not " + v.dump());
                       *field = v.get<bool>();
                     },
                     [=] { return nlohmann::json(*field); }});
}

void Settings::add(const std::string& key, std::string* field, std::vector<std::string> choices,
                   const std::string& doc) {
  std::string range = "text";
  if (!choices.empty()) {
    range.clear();
    for (const std::string& c : choices) range += (range.empty() ? "" : " | ") + c;
  }
  fields_.push_back({key, doc, range,
                     [=](const nlohmann::json& v, const std::string& what) {
                       if (!v.is_string())
                         throw std::invalid_argument(what + ": " + key + " must be a string (" + range + "), not " +
                                                     v.dump());
                       const std::string s = v.get<std::string>();
                       if (!choices.empty() && std::find(choices.begin(), choices.end(), s) == choices.end())
                         throw std::invalid_argument(what + ": " + key + " = '" + s + "' is not one of " + range);
                       *field = s;
                     },
                     [=] { return nlohmann::json(*field); }});
}

void Settings::set_one(const std::string& key, const nlohmann::json& value, const std::string& what) {
  for (Field& f : fields_) {
    if (f.key == key) {
      f.set(value, what);
      return;
    }
  }
  std::string known;
  for (const Field& f : fields_) {
    // Suggest keys that share the last component or the prefix.
    const std::string tail = key.substr(key.rfind('.') == std::string::npos ? 0 : key.rfind('.') + 1);
    if (f.key.find(tail) != std::string::npos) known += (known.empty() ? "" : ", ") + f.key;
  }
  throw std::invalid_argument(what + ": unknown key '" + key + "'" +
                              (known.empty() ? std::string(" (--list-settings shows them all)")
                                             : " (did you mean " + known + "?)"));
}

void Settings::apply(const nlohmann::json& object, const std::string& what) {
  if (!object.is_object()) throw std::invalid_argument(what + ": expected a JSON object of settings");
  for (const auto& [key, value] : flatten_json(object)) set_one(key, value, what);
}

void Settings::apply_assignment(const std::string& assignment, const std::string& what) {
  const size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw std::invalid_argument(what + ": '" + assignment + "' is not key=value");
  const std::string key = assignment.substr(0, eq), text = assignment.substr(eq + 1);
  nlohmann::json value = nlohmann::json::parse(text, nullptr, false);
  // A text setting takes the text as written: grid.configs=20 is the list "20", not a number.
  for (const Field& f : fields_)
    if (f.key == key && f.get().is_string() && !value.is_string()) value = nlohmann::json::value_t::discarded;
  if (value.is_discarded()) {
    // A bare word: a string setting. JSON text must be UTF-8 (the parser checks files; this
    // checks the command line), or every later dump of the settings, from an error message
    // to run.json, would throw nlohmann's type_error instead of reporting the value.
    value = text;
    try {
      (void)value.dump();
    } catch (const nlohmann::json::type_error&) {
      throw std::invalid_argument(what + ": the value of " + key + " is not valid UTF-8 text");
    }
  }
  set_one(key, value, what);
}

nlohmann::json Settings::to_json() const {
  nlohmann::json out = nlohmann::json::object();
  for (const Field& f : fields_) out[nlohmann::json::json_pointer("/" + [&] {
    std::string p = f.key;
    std::replace(p.begin(), p.end(), '.', '/');
    return p;
  }())] = f.get();
  return out;
}

std::string Settings::describe() const {
  size_t width = 0;
  for (const Field& f : fields_) width = std::max(width, f.key.size());
  std::ostringstream s;
  for (const Field& f : fields_) {
    s << "  " << f.key << std::string(width + 2 - f.key.size(), ' ') << f.doc << " [" << f.range
      << "; now " << f.get().dump() << "]\n";
  }
  return s.str();
}

std::vector<std::pair<std::string, nlohmann::json>> flatten_json(const nlohmann::json& object) {
  std::vector<std::pair<std::string, nlohmann::json>> out;
  flatten_into(object, "", &out);
  return out;
}

std::vector<std::string> differing_keys(const nlohmann::json& a, const nlohmann::json& b) {
  const auto fa = flatten_json(a), fb = flatten_json(b);
  std::vector<std::string> out;
  auto find = [](const std::vector<std::pair<std::string, nlohmann::json>>& v, const std::string& k) {
    for (const auto& kv : v)
      if (kv.first == k) return kv.second;
    return nlohmann::json();
  };
  for (const auto& [k, v] : fa) {
    const nlohmann::json w = find(fb, k);
    if (v != w) out.push_back(k + ": " + v.dump() + " -> " + (w.is_null() ? "(absent)" : w.dump()));
  }
  for (const auto& [k, w] : fb)
    if (find(fa, k).is_null()) out.push_back(k + ": (absent) -> " + w.dump());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace experiment
}  // namespace sf

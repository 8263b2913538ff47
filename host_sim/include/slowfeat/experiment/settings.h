// Settings: a table of named, typed, range-checked fields bound to a plain struct, so that a
// stage's configuration struct gets its JSON form, its validation, its `--set key=value`
// overrides and its key-by-key comparison from one list of fields instead of four copies.
//
//   Settings s;
//   s.add("dqn.batch", &c.dqn.batch, 1, 4096, "transitions per gradient step");
//   s.apply(json_from_file, "run.json");        // unknown keys, wrong types, ranges: errors
//   nlohmann::json resolved = s.to_json();       // every key, nested by its dots
//
// Errors are std::invalid_argument naming the source ("run.json", "--set") and the key.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sf {
namespace experiment {

class Settings {
 public:
  void add(const std::string& key, uint32_t* field, uint64_t min, uint64_t max, const std::string& doc);
  void add(const std::string& key, uint64_t* field, uint64_t min, uint64_t max, const std::string& doc);
  void add(const std::string& key, float* field, double min, double max, const std::string& doc);
  void add(const std::string& key, bool* field, const std::string& doc);
  // A string field; `choices` empty = any string.
  void add(const std::string& key, std::string* field, std::vector<std::string> choices, const std::string& doc);

  // Applies every key of a (nested) JSON object; keys not given keep their value.
  void apply(const nlohmann::json& object, const std::string& what);
  // Applies one "key=value" override (value parsed as JSON, else taken as a string).
  void apply_assignment(const std::string& assignment, const std::string& what);
  // Every field, nested by the dots of its key.
  nlohmann::json to_json() const;
  // "key  doc  (range)" lines, for --help texts and docs.
  std::string describe() const;
  // Appends every field of `other` (tables of parts make the table of the whole).
  void append(const Settings& other) { fields_.insert(fields_.end(), other.fields_.begin(), other.fields_.end()); }

 private:
  struct Field {
    std::string key, doc, range;
    std::function<void(const nlohmann::json&, const std::string&)> set;  // validates, then stores
    std::function<nlohmann::json()> get;
  };
  void set_one(const std::string& key, const nlohmann::json& value, const std::string& what);
  std::vector<Field> fields_;
};

// Dotted keys of a nested JSON object mapped to their leaf values.
std::vector<std::pair<std::string, nlohmann::json>> flatten_json(const nlohmann::json& object);
// "key: a -> b" for every key whose value differs (or exists in one object only), sorted.
std::vector<std::string> differing_keys(const nlohmann::json& a, const nlohmann::json& b);

}  // namespace experiment
}  // namespace sf

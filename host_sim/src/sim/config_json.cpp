// JSON forms of Config: one configuration as a JSON value or text, and the configuration
// file format {"format": "slowfeat.sim.configs", "version": 1, "task": ..., "configs": [...]}.
#include "slowfeat/sim/config_json.h"

#include <stdexcept>

namespace sf {
namespace sim {
namespace {

using nlohmann::json;

constexpr const char* kFormat = "slowfeat.sim.configs";
constexpr int kVersion = 1;

[[noreturn]] void fail(const std::string& what, const std::string& field, const std::string& why) {
  throw std::invalid_argument(what + "." + field + ": " + why);
}

json vec_json(Vec2 p) { return json::array({p.x, p.y}); }

Vec2 vec_from(const json& j, const std::string& what, const std::string& field) {
  if (!j.contains(field)) fail(what, field, "missing");
  const json& v = j.at(field);
  if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number()) {
    fail(what, field, "expected [x, y] in metres");
  }
  return {v[0].get<double>(), v[1].get<double>()};
}

}  // namespace

json config_to_json_value(const Config& c) {
  json d = json::array();
  for (int i = 0; i < kNumDistractors; ++i) {
    d.push_back({{"position", vec_json(c.distractor_position[static_cast<size_t>(i)])},
                 {"velocity", vec_json(c.distractor_velocity[static_cast<size_t>(i)])}});
  }
  return json{{"task", task_name(c.task)},
              {"tip_start", vec_json(c.tip_start)},
              {"goal", vec_json(c.goal)},
              {"obstacle_position", vec_json(c.obstacle_position)},
              {"obstacle_angle", c.obstacle_angle},
              {"distractors", d},
              {"distractor_colour_seed", c.distractor_colour_seed}};
}

Config config_from_json_value(const json& j, const std::string& what) {
  if (!j.is_object()) throw std::invalid_argument(what + ": expected a JSON object");
  Config c;
  if (!j.contains("task") || !j.at("task").is_string()) fail(what, "task", "missing or not a string");
  c.task = parse_task(j.at("task").get<std::string>(), what + ".task");
  c.tip_start = vec_from(j, what, "tip_start");
  c.goal = vec_from(j, what, "goal");
  c.obstacle_position = vec_from(j, what, "obstacle_position");
  if (!j.contains("obstacle_angle") || !j.at("obstacle_angle").is_number()) {
    fail(what, "obstacle_angle", "missing or not a number (radians)");
  }
  c.obstacle_angle = j.at("obstacle_angle").get<double>();
  if (!j.contains("distractors") || !j.at("distractors").is_array() ||
      j.at("distractors").size() != static_cast<size_t>(kNumDistractors)) {
    fail(what, "distractors", "expected an array of " + std::to_string(kNumDistractors) + " objects");
  }
  for (int i = 0; i < kNumDistractors; ++i) {
    const json& d = j.at("distractors")[static_cast<size_t>(i)];
    const std::string w = what + ".distractors[" + std::to_string(i) + "]";
    if (!d.is_object()) throw std::invalid_argument(w + ": expected an object");
    c.distractor_position[static_cast<size_t>(i)] = vec_from(d, w, "position");
    c.distractor_velocity[static_cast<size_t>(i)] = vec_from(d, w, "velocity");
  }
  if (!j.contains("distractor_colour_seed") || !j.at("distractor_colour_seed").is_number_unsigned()) {
    fail(what, "distractor_colour_seed", "missing or not an unsigned integer");
  }
  c.distractor_colour_seed = j.at("distractor_colour_seed").get<uint64_t>();
  validate_config(c, what);
  return c;
}

std::string config_to_json(const Config& c) { return config_to_json_value(c).dump(2); }

std::string configs_to_json(Task task, const std::vector<Config>& configs) {
  json list = json::array();
  for (size_t i = 0; i < configs.size(); ++i) {
    if (configs[i].task != task) {
      throw std::invalid_argument("configs[" + std::to_string(i) + "].task: " +
                                  task_name(configs[i].task) + " in a " + task_name(task) + " set");
    }
    list.push_back(config_to_json_value(configs[i]));
  }
  json doc{{"format", kFormat}, {"version", kVersion}, {"task", task_name(task)}, {"configs", list}};
  return doc.dump(1) + "\n";
}

Config config_from_json(const std::string& text, const std::string& what) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw std::invalid_argument(what + ": not valid JSON (" + e.what() + ")");
  }
  return config_from_json_value(j, what);
}

std::vector<Config> configs_from_json(const std::string& text, const std::string& what, Task* task) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw std::invalid_argument(what + ": not valid JSON (" + e.what() + ")");
  }
  if (!j.is_object() || j.value("format", std::string()) != kFormat) {
    throw std::invalid_argument(what + ": not a configuration file (\"format\" must be \"" +
                                kFormat + "\")");
  }
  if (!j.contains("version") || j.at("version") != kVersion) {
    throw std::invalid_argument(what + ".version: unsupported (this build reads version 1)");
  }
  if (!j.contains("task") || !j.at("task").is_string()) fail(what, "task", "missing or not a string");
  const Task t = parse_task(j.at("task").get<std::string>(), what + ".task");
  if (!j.contains("configs") || !j.at("configs").is_array()) fail(what, "configs", "missing or not an array");
  std::vector<Config> out;
  const json& list = j.at("configs");
  out.reserve(list.size());
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string w = what + ".configs[" + std::to_string(i) + "]";
    Config c = config_from_json_value(list[i], w);
    if (c.task != t) fail(w, "task", std::string(task_name(c.task)) + " in a " + task_name(t) + " file");
    out.push_back(c);
  }
  if (task != nullptr) *task = t;
  return out;
}

}  // namespace sim
}  // namespace sf

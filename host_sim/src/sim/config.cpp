// Config validation and JSON serialisation.
#include "slowfeat/sim/config.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "slowfeat/host/files.h"
#include "slowfeat/sim/config_json.h"
#include "slowfeat/sim/geometry.h"

namespace sf {
namespace sim {
namespace {

using nlohmann::json;

constexpr const char* kFormat = "slowfeat.sim.configs";
constexpr int kVersion = 1;

std::string fmt(Vec2 p) {
  std::ostringstream s;
  s << "(" << p.x << ", " << p.y << ")";
  return s.str();
}

[[noreturn]] void fail(const std::string& what, const std::string& field, const std::string& why) {
  throw std::invalid_argument(what + "." + field + ": " + why);
}

void check_finite(const std::string& what, const std::string& field, Vec2 p) {
  if (!std::isfinite(p.x) || !std::isfinite(p.y)) fail(what, field, "not a finite number");
}

// The disc of `radius` at `c` lies on the table.
void check_disc_on_table(const std::string& what, const std::string& field, Vec2 c, double radius) {
  if (std::fabs(c.x) + radius > kTableHalfX || std::fabs(c.y) + radius > kTableHalfY) {
    fail(what, field, "disc of radius " + std::to_string(radius) + " m at " + fmt(c) +
                          " m is not inside the table [-0.40, 0.40] x [-0.50, 0.50] m");
  }
}

void check_disc_apart(const std::string& what, const std::string& field, Vec2 c, double r,
                      const std::string& other, Vec2 oc, double orad) {
  if (distance(c, oc) < r + orad) {
    fail(what, field, "disc at " + fmt(c) + " m overlaps " + other + " at " + fmt(oc) + " m");
  }
}

// The obstacle's smallest gap to a table edge (negative: it sticks out).
double obstacle_edge_gap(const ObstacleShape& s) {
  double gap = INFINITY;
  for (int i = 0; i < s.count; ++i) {
    const ConvexPolygon& p = s.piece[static_cast<size_t>(i)];
    for (int k = 0; k < p.count; ++k) {
      const Vec2 v = p.v[static_cast<size_t>(k)];
      gap = std::fmin(gap, std::fmin(kTableHalfX - std::fabs(v.x), kTableHalfY - std::fabs(v.y)));
    }
  }
  return gap;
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

bool operator==(const Config& a, const Config& b) {
  return a.task == b.task && a.tip_start == b.tip_start && a.goal == b.goal &&
         a.obstacle_position == b.obstacle_position && a.obstacle_angle == b.obstacle_angle &&
         a.distractor_position == b.distractor_position &&
         a.distractor_velocity == b.distractor_velocity &&
         a.distractor_colour_seed == b.distractor_colour_seed;
}

void validate_config(const Config& c, const std::string& what) {
  if (c.task != Task::kPrimary && c.task != Task::kSecondary) fail(what, "task", "unknown task");
  check_finite(what, "tip_start", c.tip_start);
  check_finite(what, "goal", c.goal);
  check_finite(what, "obstacle_position", c.obstacle_position);
  if (!std::isfinite(c.obstacle_angle)) fail(what, "obstacle_angle", "not a finite number");
  check_disc_on_table(what, "tip_start", c.tip_start, kTipRadius);
  check_disc_on_table(what, "goal", c.goal, kGoalRadius);
  const ObstacleShape obstacle = make_obstacle(c.task, c.obstacle_position, c.obstacle_angle);
  const double edge_gap = obstacle_edge_gap(obstacle);
  if (edge_gap < 0) {
    fail(what, "obstacle_position", "the obstacle at " + fmt(c.obstacle_position) +
                                        " m (angle " + std::to_string(c.obstacle_angle) +
                                        " rad) is not inside the table");
  }
  if (edge_gap < ConfigLimits::kObstacleEdgeGap) {
    fail(what, "obstacle_position",
         "the obstacle comes within " + std::to_string(edge_gap) + " m of a table edge (minimum " +
             std::to_string(ConfigLimits::kObstacleEdgeGap) + " m keeps the free space connected)");
  }
  if (disc_intersects(c.tip_start, kTipRadius, obstacle)) {
    fail(what, "tip_start", "tip disc at " + fmt(c.tip_start) + " m overlaps the obstacle");
  }
  if (disc_intersects(c.goal, kGoalRadius, obstacle)) {
    fail(what, "goal", "goal marker at " + fmt(c.goal) + " m overlaps the obstacle");
  }
  check_disc_apart(what, "goal", c.goal, kGoalRadius, "the tip start", c.tip_start, kTipRadius);
  if (distance(c.tip_start, c.goal) < ConfigLimits::kMinStartGoalDistance) {
    fail(what, "goal", "start-goal distance " + std::to_string(distance(c.tip_start, c.goal)) +
                           " m is below the minimum 0.30 m");
  }
  for (int i = 0; i < kNumDistractors; ++i) {
    const std::string field = "distractor_position[" + std::to_string(i) + "]";
    const Vec2 p = c.distractor_position[static_cast<size_t>(i)];
    const Vec2 v = c.distractor_velocity[static_cast<size_t>(i)];
    check_finite(what, field, p);
    check_finite(what, "distractor_velocity[" + std::to_string(i) + "]", v);
    const double speed = norm(v);
    if (!(speed > 0.0) || speed > ConfigLimits::kMaxDistractorStep) {
      fail(what, "distractor_velocity[" + std::to_string(i) + "]",
           "speed " + std::to_string(speed) + " m/step outside (0, " +
               std::to_string(ConfigLimits::kMaxDistractorStep) + "]");
    }
    check_disc_on_table(what, field, p, kDistractorRadius);
    check_disc_apart(what, field, p, kDistractorRadius, "the tip start", c.tip_start, kTipRadius);
    check_disc_apart(what, field, p, kDistractorRadius, "the goal", c.goal, kGoalRadius);
    if (disc_intersects(p, kDistractorRadius, obstacle)) {
      fail(what, field, "disc at " + fmt(p) + " m overlaps the obstacle");
    }
    for (int k = 0; k < i; ++k) {
      check_disc_apart(what, field, p, kDistractorRadius,
                       "distractor_position[" + std::to_string(k) + "]",
                       c.distractor_position[static_cast<size_t>(k)], kDistractorRadius);
    }
  }
}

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

void save_configs(const std::string& path, Task task, const std::vector<Config>& configs) {
  host::write_text_atomic(path, configs_to_json(task, configs));
}

std::vector<Config> load_configs(const std::string& path, Task* task) {
  const std::vector<uint8_t> bytes = host::read_file(path);
  return configs_from_json(std::string(bytes.begin(), bytes.end()), path, task);
}

}  // namespace sim
}  // namespace sf

// Config: the initial state of one episode (SPEC section 2), its validation and its JSON
// form. A run directory stores the exact configurations it used as JSON; doubles are
// written with round-trip precision, so a reloaded configuration replays bit for bit.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "slowfeat/sim/task.h"
#include "slowfeat/sim/vec2.h"

namespace sf {
namespace sim {

struct Config {
  Task task = Task::kPrimary;
  Vec2 tip_start;                // tip centre at reset (m)
  Vec2 goal;                     // goal marker centre (m)
  Vec2 obstacle_position;        // obstacle area centroid (m)
  double obstacle_angle = 0.0;   // rotation of the obstacle about its centroid (rad, CCW)
  std::array<Vec2, kNumDistractors> distractor_position{};  // centres (m)
  // Displacement per step (m/step), |v| = kDistractorStep for sampled configurations.
  std::array<Vec2, kNumDistractors> distractor_velocity{};
  uint64_t distractor_colour_seed = 0;  // seeds the per-step distractor colours
};

bool operator==(const Config& a, const Config& b);
inline bool operator!=(const Config& a, const Config& b) { return !(a == b); }

// Clearances the sampler and the validator demand (metres). The tip moves as an exact disc
// of radius kTipRadius (tip_motion.h), so these follow from the true geometry alone.
struct ConfigLimits {
  // Minimum gap between the obstacle and every table edge: the tip disc's diameter
  // (0.06 m) plus 1 cm, so the tip passes between the obstacle and any edge (its free space
  // stays connected; tests/sim/tip_motion_test.cpp) with 5 mm to spare on either side.
  static constexpr double kObstacleEdgeGap = 2 * kTipRadius + 0.01;
  static constexpr double kMinStartGoalDistance = 0.30;
  static constexpr double kMaxDistractorStep = 0.05;
};

// Throws std::invalid_argument naming the field ("config.goal", "config.distractor[1]...")
// when the configuration breaks a constraint of SPEC section 2: something outside the
// table, overlapping objects at start, the obstacle closer than kObstacleEdgeGap to an
// edge, start-goal distance below 30 cm, bad numbers. Every goal of a valid configuration
// is reachable: its marker has the tip's radius and lies on the table and off the obstacle,
// so its centre is a free tip position, and the free space is connected.
// `what` prefixes the message (e.g. "configs.json: configs[3]").
void validate_config(const Config& config, const std::string& what = "config");

// JSON text of one configuration / of a configuration file:
// {"format": "slowfeat.sim.configs", "version": 1, "task": "...", "configs": [...]}.
std::string config_to_json(const Config& config);
std::string configs_to_json(Task task, const std::vector<Config>& configs);

// Parses and validates; throws std::invalid_argument naming `what` and the field.
Config config_from_json(const std::string& text, const std::string& what);
std::vector<Config> configs_from_json(const std::string& text, const std::string& what, Task* task);

// File forms: slowfeat/sim/config_files.h.

}  // namespace sim
}  // namespace sf

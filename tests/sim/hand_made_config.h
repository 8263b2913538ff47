// The hand-made primary configuration several twin tests share: the tip runs along y = 0 from
// x = -0.30 to the goal at x = 0.30, passing 15 cm below the obstacle centroid (inside
// tau = 0.21 for |x| < 0.147); distractors start along the bottom edge.
#pragma once

#include "slowfeat/sim/config.h"

namespace sf {
namespace sim {

inline Config hand_made_primary_config() {
  Config c;
  c.task = Task::kPrimary;
  c.tip_start = {-0.30, 0.0};
  c.goal = {0.30, 0.0};
  c.obstacle_position = {0.0, 0.15};
  c.obstacle_angle = 0.0;
  c.distractor_position = {Vec2{-0.2, -0.35}, Vec2{0.0, -0.35}, Vec2{0.2, -0.35}};
  c.distractor_velocity = {Vec2{0.01, 0.0}, Vec2{0.0, 0.01}, Vec2{-0.006, 0.008}};
  c.distractor_colour_seed = 42;
  return c;
}

}  // namespace sim
}  // namespace sf

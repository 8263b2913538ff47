// Task constants and the reward (paper Eq. 3, penalty sign as decided in SPEC section 2).
#include "slowfeat/sim/task.h"

#include <cmath>
#include <stdexcept>

namespace sf {
namespace sim {

const char* task_name(Task task) { return task == Task::kPrimary ? "primary" : "secondary"; }

Task parse_task(const std::string& name, const std::string& what) {
  if (name == "primary") return Task::kPrimary;
  if (name == "secondary") return Task::kSecondary;
  throw std::invalid_argument(what + ": unknown task '" + name + "' (expected primary or secondary)");
}

double penalty_radius(Task task) { return task == Task::kPrimary ? 0.21 : 0.28; }

Vec2 action_direction(int action) {
  // Exact unit vectors: the diagonals use 1/sqrt(2) so that every move is exactly 2 cm.
  constexpr double h = 0.70710678118654752440;
  static constexpr Vec2 kDirections[8] = {{1, 0}, {h, h}, {0, 1}, {-h, h},
                                          {-1, 0}, {-h, -h}, {0, -1}, {h, -h}};
  if (action < 0 || action >= 8) return {0.0, 0.0};
  return kDirections[action];
}

int toward_goal_action(Vec2 tip, Vec2 goal) {
  const Vec2 d = goal - tip;
  if (d.x == 0.0 && d.y == 0.0) return kNoOpAction;
  // Direction k * 45 degrees closest to the line: round the angle to the nearest octant.
  constexpr double kOctant = 0.78539816339744830962;
  const long k = std::lround(std::atan2(d.y, d.x) / kOctant);
  return static_cast<int>(((k % 8) + 8) % 8);
}

double reward(Task task, const RewardDistances& before, const RewardDistances& after) {
  if (after.tip_goal < kGoalReachedDistance) return kRewardGoal;
  const double delta_goal = before.tip_goal - after.tip_goal;  // > 0: moved towards the goal
  if (after.tip_obstacle > penalty_radius(task)) return kRewardScale * delta_goal;
  // > 0: moved towards the obstacle; the paper's text penalises exactly that.
  const double delta_obstacle = before.tip_obstacle - after.tip_obstacle;
  return kRewardScale * (delta_goal - std::fmax(delta_obstacle, 0.0));
}

}  // namespace sim
}  // namespace sf

// The two tasks of SPEC section 2 and the reward of the paper's Eq. 3.
#pragma once

#include <string>

#include "slowfeat/sim/vec2.h"

namespace sf {
namespace sim {

// kPrimary: the source task (rectangular obstacle); kSecondary: the transfer task (L-shape).
enum class Task { kPrimary, kSecondary };

// "primary" / "secondary".
const char* task_name(Task task);
// Parses "primary" / "secondary"; throws std::invalid_argument naming `what` otherwise.
Task parse_task(const std::string& name, const std::string& what);

// Geometry and episode constants (metres, steps).
constexpr double kTableHalfX = 0.40;    // table x in [-0.40, 0.40]
constexpr double kTableHalfY = 0.50;    // table y in [-0.50, 0.50]
constexpr double kTipRadius = 0.03;
constexpr double kGoalRadius = 0.03;    // the goal's body: placement and clearance (SPEC 2)
constexpr double kGoalReachedDistance = 0.05;
// The drawn marker covers exactly where an episode ends (tip centre within 5 cm), not the
// SPEC's 3 cm disc, which shows only the middle of the region that pays. Paired screen on two
// seeds: 73.0 against 64.8 % of the path (docs/learning.md, issue 18). A build-time choice (the
// frames are the twin's identity); drawn under the obstacle, so it never hides an obstacle pixel.
constexpr double kGoalMarkerRadius = kGoalReachedDistance;
constexpr double kDistractorRadius = 0.025;
constexpr double kStepLength = 0.02;    // tip move per action
constexpr double kDistractorStep = 0.01;  // distractor move per step
constexpr int kNumDistractors = 3;
constexpr int kNumActions = 9;          // 0..7: direction k*45 degrees (0 = +x); 8: no-op
constexpr int kNoOpAction = 8;
constexpr int kMaxSteps = 200;
constexpr double kRewardGoal = 10.0;
constexpr double kRewardScale = 10.0;

// Radius of the penalty region around the obstacle centroid (0.21 m / 0.28 m).
double penalty_radius(Task task);

// Unit move of action a (0..7), table frame.
Vec2 action_direction(int action);
// The move (of the 8 directions) closest in angle to the straight line from `tip` to `goal`,
// the no-op when they coincide: the scripted reference policy's move, and the one every
// "step toward the goal" in the project takes (ties between two octants round away from 0).
int toward_goal_action(Vec2 tip, Vec2 goal);

// Distances at one time step, the inputs of the reward.
struct RewardDistances {
  double tip_goal = 0.0;      // ||tip - goal||
  double tip_obstacle = 0.0;  // ||tip - obstacle centroid||
};

// Eq. 3 with the penalty sign (SPEC section 2): 10 if the goal is reached; else
// 10 * Delta(tip, goal) outside the tau region; else 10 * (Delta(tip, goal) -
// relu(Delta(tip, obstacle))), with Delta(x, y) = ||x(t-1)-y(t-1)|| - ||x(t)-y(t)||.
double reward(Task task, const RewardDistances& before, const RewardDistances& after);

}  // namespace sim
}  // namespace sf

// Config equality and validation (the JSON forms: config_json.cpp; files: host/config_files.h).
#include "slowfeat/sim/config.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "slowfeat/sim/geometry.h"

namespace sf {
namespace sim {
namespace {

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

}  // namespace sim
}  // namespace sf

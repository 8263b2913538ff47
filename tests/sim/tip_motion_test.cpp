#include "slowfeat/sim/tip_motion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <vector>

#include "slowfeat/sim/config_sampler.h"
#include "slowfeat/sim/geometry.h"
#include "slowfeat/sim/world.h"
#include "hand_made_config.h"

namespace {

using namespace sf::sim;

constexpr double kGap = TipMotion::kContactGap;
const double kAlong45 = kStepLength * std::cos(std::acos(-1.0) / 4);  // 1.414 cm

Vec2 action_move(int action) { return kStepLength * action_direction(action); }

// Gap between the tip disc at `p` and the obstacle (exact distance).
double obstacle_gap(Vec2 p, const ObstacleShape& o) {
  double d = INFINITY;
  for (int i = 0; i < o.count; ++i) d = std::fmin(d, distance_to_polygon(p, o.piece[static_cast<size_t>(i)], nullptr));
  return d - kTipRadius;
}

// The rectangle x in [-0.15, 0.15], y in [-0.04, 0.04].
ObstacleShape centred_rectangle() { return make_obstacle(Task::kPrimary, {0.0, 0.0}, 0.0); }

TEST(TipMotion, FreeMovesAreExactlyTheAction) {
  const ObstacleShape o = make_obstacle(Task::kPrimary, {0.0, 0.3}, 0.0);
  const Vec2 p{-0.1, -0.2};
  for (int a = 0; a < kNumActions; ++a) {
    EXPECT_EQ(move_tip(p, action_move(a), o), p + action_move(a)) << "action " << a;
  }
}

TEST(TipMotion, MoveStraightIntoASurfaceStopsAtContact) {
  const ObstacleShape o = centred_rectangle();
  // The table's +x edge, 1.1 cm ahead.
  const Vec2 p{kTableHalfX - kTipRadius - 0.011, 0.3};
  const Vec2 q = move_tip(p, action_move(0), o);
  EXPECT_NEAR(q.x, kTableHalfX - kTipRadius - kGap, 1e-15);
  EXPECT_EQ(q.y, p.y);
  EXPECT_EQ(move_tip(q, action_move(0), o), q);  // pushing on: it stays, nothing pushes it out
  // The rectangle's lower face, 1.3 cm ahead.
  const Vec2 r{0.05, -0.04 - kTipRadius - 0.013};
  const Vec2 s = move_tip(r, action_move(2), o);
  EXPECT_NEAR(s.y, -0.04 - kTipRadius - kGap, 1e-15);
  EXPECT_EQ(s.x, r.x);
  EXPECT_EQ(move_tip(s, action_move(2), o), s);
  // A rotated face of the L (any direction, not only the actions'): along its inward normal.
  const ObstacleShape l = make_obstacle(Task::kSecondary, {0.02, -0.05}, 0.7);
  const ConvexPolygon& bar = l.piece[0];
  const Vec2 a = bar.v[0], b = bar.v[1];  // the long bar's outer long side
  const Vec2 n = (1.0 / distance(a, b)) * Vec2{b.y - a.y, a.x - b.x};
  const Vec2 mid = 0.5 * (a + b);
  const Vec2 u = move_tip(mid + (kTipRadius + 0.013) * n, -0.02 * n, l);
  EXPECT_NEAR(u.x, (mid + (kTipRadius + kGap) * n).x, 1e-12);
  EXPECT_NEAR(u.y, (mid + (kTipRadius + kGap) * n).y, 1e-12);
  EXPECT_NEAR(obstacle_gap(u, l), kGap, 1e-12);
}

TEST(TipMotion, DiagonalMoveIntoASurfaceKeepsItsTangentialPart) {
  const ObstacleShape o = centred_rectangle();
  // Starting 4 mm below the rectangle's lower face, action 1 (+x, +y): the first step moves
  // freely, then slides; every step advances exactly 2 cos(45 deg) cm along the face.
  Vec2 p{-0.12, -0.04 - kTipRadius - 0.004};
  for (int k = 0; k < 8; ++k) {
    const Vec2 q = move_tip(p, action_move(1), o);
    EXPECT_NEAR(q.x - p.x, kAlong45, 1e-15) << k;
    p = q;
  }
  EXPECT_NEAR(p.y, -0.04 - kTipRadius - kGap, 1e-15);
  // The same along the table's top edge with action 3 (-x, +y).
  Vec2 t{0.2, kTableHalfY - kTipRadius - 0.001};
  for (int k = 0; k < 8; ++k) {
    const Vec2 q = move_tip(t, action_move(3), o);
    EXPECT_NEAR(t.x - q.x, kAlong45, 1e-15) << k;
    t = q;
  }
  EXPECT_NEAR(t.y, kTableHalfY - kTipRadius - kGap, 1e-15);
  // Against a rotated face every action keeps exactly its component along the face.
  const ObstacleShape l = make_obstacle(Task::kSecondary, {0.02, -0.05}, 0.7);
  const ConvexPolygon& bar = l.piece[0];
  const Vec2 a = bar.v[0], b = bar.v[1];
  const Vec2 n = (1.0 / distance(a, b)) * Vec2{b.y - a.y, a.x - b.x};
  const Vec2 resting = 0.5 * (a + b) + (kTipRadius + kGap) * n;
  for (int action = 0; action < 8; ++action) {
    const Vec2 d = action_move(action);
    const double into = dot(d, n);
    const Vec2 expected = into < 0 ? resting + (d - into * n) : resting + d;
    const Vec2 q = move_tip(resting, d, l);
    EXPECT_NEAR(q.x, expected.x, 1e-12) << action;
    EXPECT_NEAR(q.y, expected.y, 1e-12) << action;
    EXPECT_GE(obstacle_gap(q, l), TipMotion::kCollisionGap) << action;
  }
}

TEST(TipMotion, InnerCornerOfTheLHoldsTheTipAndLetsItSlideOut) {
  const ObstacleShape l = make_obstacle(Task::kSecondary, {0.0, 0.0}, 0.0);
  // The L's own frame: long bar [0, 0.30] x [0, 0.08], short bar [0, 0.08] x [0, 0.20];
  // the inner corner at (0.08, 0.08), where the tip rests touching both bars.
  const Vec2 origin = l.piece[0].v[0];
  const Vec2 corner = origin + Vec2{0.08 + kTipRadius + kGap, 0.08 + kTipRadius + kGap};
  Vec2 p = corner + Vec2{0.03, 0.025};
  for (int k = 0; k < 4; ++k) {
    const Vec2 q = move_tip(p, action_move(5), l);  // (-x, -y) into the corner
    EXPECT_LE(distance(p, q), kStepLength + 1e-15);
    EXPECT_GE(obstacle_gap(q, l), TipMotion::kCollisionGap);
    p = q;
  }
  EXPECT_NEAR(p.x, corner.x, 1e-15);
  EXPECT_NEAR(p.y, corner.y, 1e-15);
  // Into the corner or either bar: no motion, no tunnelling.
  for (int action : {4, 5, 6}) EXPECT_EQ(move_tip(p, action_move(action), l), p) << action;
  // Along either bar, or away: it moves.
  const Vec2 up = move_tip(p, action_move(3), l);  // (-x, +y): slides up the short bar
  EXPECT_NEAR(up.x, p.x, 1e-15);
  EXPECT_NEAR(up.y - p.y, kAlong45, 1e-15);
  const Vec2 right = move_tip(p, action_move(7), l);  // (+x, -y): slides along the long bar
  EXPECT_NEAR(right.x - p.x, kAlong45, 1e-15);
  EXPECT_NEAR(right.y, p.y, 1e-15);
  for (int action : {0, 1, 2}) EXPECT_EQ(move_tip(p, action_move(action), l), p + action_move(action)) << action;
}

TEST(TipMotion, TableCornerHoldsTheTip) {
  const ObstacleShape o = centred_rectangle();
  const Vec2 corner{kTableHalfX - kTipRadius - kGap, kTableHalfY - kTipRadius - kGap};
  Vec2 p = corner - Vec2{0.05, 0.03};
  for (int k = 0; k < 5; ++k) p = move_tip(p, action_move(1), o);
  EXPECT_NEAR(p.x, corner.x, 1e-15);
  EXPECT_NEAR(p.y, corner.y, 1e-15);
  for (int action : {0, 1, 2}) EXPECT_EQ(move_tip(p, action_move(action), o), p) << action;
  EXPECT_NEAR(p.x - move_tip(p, action_move(3), o).x, kAlong45, 1e-15);
  EXPECT_NEAR(p.y - move_tip(p, action_move(7), o).y, kAlong45, 1e-15);
}

TEST(TipMotion, PushingOnAnOuterCornerRoundsItWithinAFewSteps) {
  const ObstacleShape o = centred_rectangle();
  // Below the rectangle's lower right corner (0.15, -0.04), 1 cm to the right of it, pushing
  // +y: the disc meets the rounded corner and slides off it.
  Vec2 p{0.16, -0.04 - kTipRadius - 0.01};
  int steps = 0;
  while (p.y < -0.04 && steps < 10) {
    const Vec2 q = move_tip(p, action_move(2), o);
    EXPECT_LE(distance(p, q), kStepLength + 1e-15);
    EXPECT_GT(distance(p, q), 0.005) << "stuck at step " << steps;
    EXPECT_GE(obstacle_gap(q, o), TipMotion::kCollisionGap);
    p = q;
    ++steps;
  }
  EXPECT_GE(p.y, -0.04);
  EXPECT_GT(p.x, 0.15 + kTipRadius);
  EXPECT_LE(steps, 4);
}

TEST(TipMotion, TipPassesBetweenTheObstacleAndAnEdgeAtTheMinimumGap) {
  // A rotated rectangle whose lowest corner is ConfigLimits::kObstacleEdgeGap above the bottom
  // edge (the narrowest corridor a valid configuration can have).
  Config c = hand_made_primary_config();
  c.obstacle_angle = 0.4;
  const ObstacleShape at_origin = make_obstacle(Task::kPrimary, {0.0, 0.0}, c.obstacle_angle);
  double lowest = INFINITY, leftmost = INFINITY, rightmost = -INFINITY;
  for (const Vec2& v : at_origin.piece[0].v) {
    lowest = std::fmin(lowest, v.y);
    leftmost = std::fmin(leftmost, v.x);
    rightmost = std::fmax(rightmost, v.x);
  }
  c.obstacle_position = {0.0, -kTableHalfY + ConfigLimits::kObstacleEdgeGap - lowest + 1e-9};
  c.distractor_position = {Vec2{-0.2, 0.35}, Vec2{0.0, 0.35}, Vec2{0.2, 0.35}};
  ASSERT_NO_THROW(validate_config(c));
  const ObstacleShape o = make_obstacle(c.task, c.obstacle_position, c.obstacle_angle);
  // Along the bottom edge with action 7 (+x, -y): it slides under the obstacle without a snag.
  Vec2 p{leftmost - 0.08, -kTableHalfY + kTipRadius + 0.002};
  p = move_tip(p, action_move(7), o);
  int steps = 0;
  while (p.x < rightmost + 0.05) {
    const Vec2 q = move_tip(p, action_move(7), o);
    ASSERT_NEAR(q.x - p.x, kAlong45, 1e-15) << "snag at x = " << p.x;
    ASSERT_GE(obstacle_gap(q, o), 0.005);
    p = q;
    ASSERT_LT(++steps, 40);
  }
}

// Breadth-first search over the tip positions the 8 moves reach from the start (positions
// merged on a 1 cm grid); true when one comes within kGoalReachedDistance of the goal.
bool goal_reachable(const Config& c) {
  const ObstacleShape o = make_obstacle(c.task, c.obstacle_position, c.obstacle_angle);
  constexpr double kCell = 0.01;
  const int nx = static_cast<int>(2 * kTableHalfX / kCell) + 1, ny = static_cast<int>(2 * kTableHalfY / kCell) + 1;
  std::vector<char> seen(static_cast<size_t>(nx * ny), 0);
  auto visit = [&](Vec2 p) {
    const int i = static_cast<int>((p.x + kTableHalfX) / kCell), j = static_cast<int>((p.y + kTableHalfY) / kCell);
    char& s = seen[static_cast<size_t>(j * nx + i)];
    const bool fresh = s == 0;
    s = 1;
    return fresh;
  };
  std::deque<Vec2> queue{c.tip_start};
  visit(c.tip_start);
  while (!queue.empty()) {
    const Vec2 p = queue.front();
    queue.pop_front();
    if (distance(p, c.goal) < kGoalReachedDistance) return true;
    for (int a = 0; a < 8; ++a) {
      const Vec2 q = move_tip(p, action_move(a), o);
      if (visit(q)) queue.push_back(q);
    }
  }
  return false;
}

TEST(TipMotion, EveryGoalIsReachableWithinFiveCentimetres) {
  for (Task task : {Task::kPrimary, Task::kSecondary}) {
    sf::Pcg32 rng(41);
    const std::vector<Config> configs = sample_configs(task, 40, rng);
    for (size_t i = 0; i < configs.size(); ++i) EXPECT_TRUE(goal_reachable(configs[i])) << task_name(task) << " " << i;
  }
  // Goals whose markers touch the obstacle or the table edges: the L's inner corner, a table
  // corner; and the start beyond the narrowest corridor.
  Config c = hand_made_primary_config();
  c.task = Task::kSecondary;
  c.obstacle_position = {0.0, 0.15};
  const Vec2 origin = make_obstacle(c.task, c.obstacle_position, 0.0).piece[0].v[0];
  c.goal = origin + Vec2{0.08 + kGoalRadius + 1e-6, 0.08 + kGoalRadius + 1e-6};
  c.tip_start = {-0.30, -0.30};
  ASSERT_NO_THROW(validate_config(c));
  EXPECT_TRUE(goal_reachable(c));
  c.goal = {kTableHalfX - kGoalRadius, kTableHalfY - kGoalRadius};
  ASSERT_NO_THROW(validate_config(c));
  EXPECT_TRUE(goal_reachable(c));
}

TEST(TipMotion, RandomWalksNeverJumpOverlapOrLeaveTheTable) {
  // 100 sampled configurations x 1000 World steps per task. The walk keeps an action for 8
  // steps on average, so it pushes into the obstacle and the edges and slides along them.
  constexpr int kConfigs = 100, kSteps = 1000;
  for (Task task : {Task::kPrimary, Task::kSecondary}) {
    sf::Pcg32 config_rng(31, task == Task::kPrimary ? 1 : 2);
    const std::vector<Config> configs = sample_configs(task, kConfigs, config_rng);
    sf::Pcg32 rng(9, task == Task::kPrimary ? 1 : 2);
    long steps = 0, short_moves = 0, touching_obstacle = 0;
    double longest = 0.0;
    for (size_t e = 0; e < configs.size(); ++e) {
      World world(configs[e]);
      int action = static_cast<int>(rng.below(kNumActions));
      for (int k = 0; k < kSteps; ++k, ++steps) {
        if (rng.below(8) == 0) action = static_cast<int>(rng.below(kNumActions));
        const Vec2 before = world.tip();
        world.step(action);
        const Vec2 tip = world.tip();
        const double length = distance(before, tip);
        longest = std::fmax(longest, length);
        ASSERT_LE(length, kStepLength + 1e-6) << task_name(task) << " config " << e << " step " << k;
        if (action != kNoOpAction && length < kStepLength - 1e-9) ++short_moves;
        // libccd, independently of the motion's own geometry: no overlap, no penetration.
        ASSERT_FALSE(disc_intersects(tip, kTipRadius, world.obstacle())) << task_name(task) << " config " << e << " step " << k;
        ASSERT_EQ(disc_penetration_depth(tip, kTipRadius, world.obstacle()), 0.0);
        if (disc_intersects(tip, kTipRadius + 1e-6, world.obstacle())) ++touching_obstacle;
        ASSERT_LE(std::fabs(tip.x) + kTipRadius, kTableHalfX);
        ASSERT_LE(std::fabs(tip.y) + kTipRadius, kTableHalfY);
      }
    }
    EXPECT_EQ(steps, kConfigs * kSteps);
    EXPECT_LE(longest, kStepLength + 1e-15) << task_name(task);
    // The checks ran where they matter: many moves were cut short by a contact, and
    // thousands of steps ended within 1 um of the obstacle.
    EXPECT_GT(short_moves, steps / 10) << task_name(task);
    EXPECT_GT(touching_obstacle, 2000) << task_name(task);
  }
}

}  // namespace

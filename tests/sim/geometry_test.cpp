#include "slowfeat/sim/geometry.h"

#include <gtest/gtest.h>

#include <cmath>

namespace {

using namespace sf::sim;

TEST(Geometry, ObstacleAreasAndCentroids) {
  const ObstacleShape r = make_obstacle_local(Task::kPrimary);
  EXPECT_EQ(r.count, 1);
  EXPECT_NEAR(r.area, 0.30 * 0.08, 1e-12);
  EXPECT_NEAR(r.piece[0].v[0].x, -0.15, 1e-12);
  const ObstacleShape l = make_obstacle_local(Task::kSecondary);
  EXPECT_EQ(l.count, 2);
  // 30x8 + 20x8 sharing the 8x8 corner square.
  EXPECT_NEAR(l.area, 0.024 + 0.016 - 0.0064, 1e-12);
  // The long bar's corner (0, 0) sits at minus the centroid (0.118571.., 0.068571..).
  EXPECT_NEAR(l.piece[0].v[0].x, -(0.024 * 0.15 + 0.0096 * 0.04) / 0.0336, 1e-12);
  EXPECT_NEAR(l.piece[0].v[0].y, -(0.024 * 0.04 + 0.0096 * 0.14) / 0.0336, 1e-12);
  // Placing moves the centroid and rotates about it.
  const ObstacleShape p = make_obstacle(Task::kPrimary, {0.1, 0.2}, std::acos(-1.0) / 2);
  EXPECT_NEAR(p.piece[0].v[0].x, 0.1 + 0.04, 1e-12);
  EXPECT_NEAR(p.piece[0].v[0].y, 0.2 - 0.15, 1e-12);
}

TEST(Geometry, CapsuleAgainstRectangle) {
  // Rectangle x in [-0.15, 0.15], y in [-0.04, 0.04].
  const ObstacleShape r = make_obstacle(Task::kPrimary, {0, 0}, 0.0);
  // A path crossing it.
  EXPECT_TRUE(capsule_intersects(Vec2{0, -0.3}, Vec2{0, 0.3}, 0.03, r));
  // Passing below with 1 mm to spare, and touching by 1 mm.
  EXPECT_FALSE(capsule_intersects(Vec2{-0.3, -0.071}, Vec2{0.3, -0.071}, 0.03, r));
  EXPECT_TRUE(capsule_intersects(Vec2{-0.3, -0.069}, Vec2{0.3, -0.069}, 0.03, r));
  // Ending short of it (the capsule's cap counts): 1 mm gap, 1 mm overlap.
  EXPECT_FALSE(capsule_intersects(Vec2{-0.5, 0}, Vec2{-0.181, 0}, 0.03, r));
  EXPECT_TRUE(capsule_intersects(Vec2{-0.5, 0}, Vec2{-0.179, 0}, 0.03, r));
  // Near a corner: the rounded end misses where a box would hit.
  EXPECT_FALSE(disc_intersects(Vec2{0.15 + 0.022, 0.04 + 0.022}, 0.03, r));  // 3.11 cm away
  EXPECT_TRUE(disc_intersects(Vec2{0.15 + 0.02, 0.04 + 0.02}, 0.03, r));     // 2.83 cm away
  // The L: the notch between the bars is free.
  const ObstacleShape l = make_obstacle(Task::kSecondary, {0, 0}, 0.0);
  const Vec2 notch = Vec2{0.20, 0.15} + l.piece[0].v[0];  // 12 cm right of the short bar
  EXPECT_FALSE(disc_intersects(notch, 0.03, l));
  EXPECT_TRUE(disc_intersects(Vec2{0.04, 0.15} + l.piece[0].v[0], 0.03, l));
}

TEST(Geometry, PenetrationDepthAndClearance) {
  const ObstacleShape r = make_obstacle(Task::kPrimary, {0, 0}, 0.0);
  EXPECT_NEAR(disc_penetration_depth({0.0, -0.06}, 0.03, r), 0.01, 1e-6);
  EXPECT_EQ(disc_penetration_depth({0.0, -0.08}, 0.03, r), 0.0);
  EXPECT_NEAR(disc_clearance({0.0, -0.10}, 0.03, r), 0.03, 1e-6);
  EXPECT_NEAR(disc_clearance({0.15 + 0.03, 0.04 + 0.04}, 0.03, r), 0.02, 1e-6);  // corner: 5 cm
  EXPECT_EQ(disc_clearance({0.0, 0.0}, 0.03, r), 0.0);
  const ObstacleShape l = make_obstacle(Task::kSecondary, {0, 0}, 0.3);
  // Clearance and intersection agree on a sweep of points.
  for (int i = 0; i < 200; ++i) {
    const Vec2 p{-0.3 + 0.003 * i, 0.05 - 0.001 * i};
    const double c = disc_clearance(p, 0.03, l);
    if (c > 1e-5) {
      EXPECT_FALSE(disc_intersects(p, 0.03, l)) << i;
    }
    if (c == 0.0) {
      EXPECT_TRUE(disc_intersects(p, 0.0301, l)) << i;
    }
  }
}

}  // namespace

#include "slowfeat/sim/ur10_kinematics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "slowfeat/sim/task.h"

namespace {

using namespace sf::sim;

constexpr double kPi = 3.14159265358979323846;

Point3 flange_in_table(const JointAngles& q) {
  const ArmFrames f = ur10_forward(q);
  return {f.origin[6].x + kBaseX, f.origin[6].y + kBaseY, f.origin[6].z};
}

TEST(Ur10Kinematics, ForwardOfZeroPoseMatchesDhChain) {
  // All joints at 0: the arm lies stretched along x: x = a2 + a3, y = -(d4 + d6), z = d1 - d5.
  const ArmFrames f = ur10_forward({0, 0, 0, 0, 0, 0});
  EXPECT_NEAR(f.origin[6].x, Ur10Dh::a2 + Ur10Dh::a3, 1e-12);
  EXPECT_NEAR(f.origin[6].y, -(Ur10Dh::d4 + Ur10Dh::d6), 1e-12);
  EXPECT_NEAR(f.origin[6].z, Ur10Dh::d1 - Ur10Dh::d5, 1e-12);
}

TEST(Ur10Kinematics, ForwardOfInverseIsIdentityOverDenseTableGrid) {
  // 1 cm grid over the whole table, edges included.
  double worst = 0.0;
  for (int i = 0; i <= 80; ++i) {
    for (int j = 0; j <= 100; ++j) {
      const Vec2 tip{-kTableHalfX + 0.01 * i, -kTableHalfY + 0.01 * j};
      JointAngles q;
      ASSERT_TRUE(ur10_inverse_tool_down(tip, &q).is_ok()) << tip.x << " " << tip.y;
      const Point3 p = flange_in_table(q);
      const Vec2 on_table = ur10_tip(q);
      ASSERT_TRUE(on_table.x == p.x && on_table.y == p.y) << "ur10_tip is not the flange on the table";
      worst = std::fmax(worst, std::fabs(p.x - tip.x) + std::fabs(p.y - tip.y) +
                                   std::fabs(p.z - kFlangeHeight));
      const ArmFrames f = ur10_forward(q);
      ASSERT_NEAR(f.tool_axis.z, -1.0, 1e-9) << "tool not pointing down";
      ASSERT_NEAR(q[4], -kPi / 2, 1e-9) << "wrist branch W=-1 has theta5 = -pi/2";
      // Elbow up: the elbow above the line from the shoulder to the wrist-1 joint.
      const Point3 s = f.origin[1], e = f.origin[2], w = f.origin[4];
      const double t = ((e.x - s.x) * (w.x - s.x) + (e.y - s.y) * (w.y - s.y)) /
                       ((w.x - s.x) * (w.x - s.x) + (w.y - s.y) * (w.y - s.y));
      ASSERT_GT(e.z, s.z + t * (w.z - s.z)) << "elbow down at " << tip.x << " " << tip.y;
    }
  }
  EXPECT_LT(worst, 1e-6);
}

TEST(Ur10Kinematics, JointAnglesContinuousAlongStraightPaths) {
  // Diagonals and edges of the table in 1 mm steps: no joint jumps by more than 0.1 rad (a
  // branch flip or a 2 pi wrap would jump by ~1 rad or more). The steepest place is the
  // near edge, where the elbow is almost folded (theta2 changes ~0.03 rad per mm there).
  const Vec2 paths[][2] = {{{-0.4, -0.5}, {0.4, 0.5}},  {{-0.4, 0.5}, {0.4, -0.5}},
                           {{-0.4, -0.5}, {-0.4, 0.5}}, {{0.4, -0.5}, {0.4, 0.5}},
                           {{-0.4, 0.0}, {0.4, 0.0}},   {{0.0, -0.5}, {0.0, 0.5}}};
  for (const auto& path : paths) {
    JointAngles prev;
    ASSERT_TRUE(ur10_inverse_tool_down(path[0], &prev).is_ok());
    const int n = static_cast<int>(distance(path[0], path[1]) / 0.001);
    for (int k = 1; k <= n; ++k) {
      const Vec2 p = path[0] + (static_cast<double>(k) / n) * (path[1] - path[0]);
      JointAngles q;
      ASSERT_TRUE(ur10_inverse_tool_down(p, &q).is_ok());
      for (size_t j = 0; j < 6; ++j) {
        ASSERT_LT(std::fabs(q[j] - prev[j]), 0.1) << "joint " << j + 1 << " jumps at " << p.x << ", " << p.y;
      }
      prev = q;
    }
  }
}

TEST(Ur10Kinematics, ReachMarginsPositiveOverTableAndIkFailsOutside) {
  double inner = 1e9, outer = 1e9, fold = 1e9;
  for (int i = 0; i <= 80; ++i) {
    for (int j = 0; j <= 100; ++j) {
      const ReachMargins m = ur10_reach_margins({-kTableHalfX + 0.01 * i, -kTableHalfY + 0.01 * j});
      inner = std::fmin(inner, m.inner);
      outer = std::fmin(outer, m.outer);
      fold = std::fmin(fold, m.fold);
    }
  }
  // Measured margins (docs/twin.md): 3.6 cm inner, 19 cm outer, 2.5 cm fold.
  EXPECT_GT(inner, 0.03);
  EXPECT_GT(outer, 0.15);
  EXPECT_GT(fold, 0.02);
  // Along the +x ray from the base: IK succeeds exactly where all margins are positive.
  int transitions = 0;
  bool prev_ok = false;
  for (int k = 0; k <= 2000; ++k) {
    const Vec2 p{kBaseX + 0.001 * k, 0.0};
    JointAngles q;
    const sf::Status s = ur10_inverse_tool_down(p, &q);
    const ReachMargins m = ur10_reach_margins(p);
    const bool margins_ok = m.inner > 0 && m.outer >= 0 && m.fold >= 0;
    ASSERT_EQ(s.is_ok(), margins_ok) << "at x = " << p.x;
    if (!s.is_ok()) {
      EXPECT_EQ(s.code(), sf::StatusCode::kUnreachable);
    }
    if (k > 0 && s.is_ok() != prev_ok) ++transitions;
    prev_ok = s.is_ok();
  }
  EXPECT_EQ(transitions, 2);  // unreachable near the base axis and beyond ~1.3 m
}

TEST(Ur10Kinematics, IkRejectsUnreachableAndNonFinitePoints) {
  JointAngles q{};
  const JointAngles untouched = q;
  sf::Status s = ur10_inverse_tool_down({kBaseX, kBaseY}, &q);  // on the base axis
  EXPECT_EQ(s.code(), sf::StatusCode::kUnreachable);
  EXPECT_NE(std::string(s.message()).find("shoulder offset"), std::string::npos);
  s = ur10_inverse_tool_down({kBaseX + 1.5, 0.0}, &q);  // beyond reach
  EXPECT_EQ(s.code(), sf::StatusCode::kUnreachable);
  EXPECT_NE(std::string(s.message()).find("out of reach"), std::string::npos);
  s = ur10_inverse_tool_down({std::nan(""), 0.0}, &q);
  EXPECT_EQ(s.code(), sf::StatusCode::kNumerical);
  EXPECT_EQ(q, untouched);
}

}  // namespace

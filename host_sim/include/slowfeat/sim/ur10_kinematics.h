// UR10 kinematics for the planar twin (SPEC section 2): forward kinematics from the
// standard Denavit-Hartenberg parameters and the closed-form inverse kinematics of
// K. Hawkins, "Analytic Inverse Kinematics for the Universal Robots UR-5/UR-10 Arms" (2013),
// restricted to a tool pointing straight down at a fixed flange height.
//
// Conventions: the base frame has its z axis up along joint 1 and sits at (kBaseX, kBaseY)
// of the table frame with the same x/y orientation (x towards the table). Lengths in metres,
// angles in radians. The solution branch is fixed: shoulder S=-1, wrist W=-1
// (theta5 = -pi/2), elbow up E=+1, the branch of the UR home pose; theta6 is chosen so that
// the tool keeps one fixed yaw in the table frame, which makes it continuous over the table.
#pragma once

#include <array>

#include "slowfeat/core/status.h"
#include "slowfeat/sim/vec2.h"

namespace sf {
namespace sim {

// Standard DH parameters of the UR10 (Universal Robots' published values).
struct Ur10Dh {
  static constexpr double d1 = 0.1273;
  static constexpr double a2 = -0.612;
  static constexpr double a3 = -0.5723;
  static constexpr double d4 = 0.163941;
  static constexpr double d5 = 0.1157;
  static constexpr double d6 = 0.0922;
};

// Base axis position in the table frame: the middle of the long -x edge, 0.20 m off the table.
constexpr double kBaseX = -0.60;
constexpr double kBaseY = 0.0;
// Flange height above the base mounting plane (tool pointing straight down).
constexpr double kFlangeHeight = 0.10;

using JointAngles = std::array<double, 6>;

// A 3-D point in the base frame (metres).
struct Point3 {
  double x = 0.0, y = 0.0, z = 0.0;
};

// Origins of the DH frames 0..6 (frame 0 = base, frame 6 = flange), in the base frame.
struct ArmFrames {
  std::array<Point3, 7> origin;
  // Tool (flange z) axis, unit vector in the base frame.
  Point3 tool_axis;
};

ArmFrames ur10_forward(const JointAngles& q);

// Flange position of the tool-down pose for a tip at `tip` (table frame), in the base frame.
Point3 flange_target(Vec2 tip);
// Where a base-frame point lies on the table (table-frame x, y): the inverse of flange_target's
// offset.
Vec2 table_xy(const Point3& p);
// The tip on the table for joint angles `q` (the flange's origin, as the twin places its tip).
Vec2 ur10_tip(const JointAngles& q);

// Joint angles putting the flange above `tip` (table frame) at kFlangeHeight with the tool
// pointing down, on the fixed branch. kUnreachable when the point is outside the reachable
// set of that branch (too close to the base axis or out of reach); kNumerical for NaN/Inf.
Status ur10_inverse_tool_down(Vec2 tip, JointAngles* q);

// Reach margins of the branch at `tip`: how far (metres) the wrist centre is from the
// inner and outer limits of the solution set. Both positive inside the reachable set.
struct ReachMargins {
  double inner = 0.0;  // radial distance beyond the shoulder offset d4 (theta1 exists)
  double outer = 0.0;  // |a2| + |a3| minus the shoulder-to-wrist distance (theta3 exists)
  double fold = 0.0;   // shoulder-to-wrist distance minus ||a2| - |a3|| (elbow not over-folded)
};
ReachMargins ur10_reach_margins(Vec2 tip);

}  // namespace sim
}  // namespace sf

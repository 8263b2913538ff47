// UR10 forward kinematics (standard DH) and Hawkins' closed-form inverse kinematics for the
// tool-down pose. See ur10_kinematics.h for the conventions and the branch.
#include "slowfeat/sim/ur10_kinematics.h"

#include <cmath>

namespace sf {
namespace sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Homogeneous transform, row-major.
struct Mat4 {
  double m[4][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
};

Mat4 mul(const Mat4& a, const Mat4& b) {
  Mat4 r;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      double s = 0.0;
      for (int k = 0; k < 4; ++k) s += a.m[i][k] * b.m[k][j];
      r.m[i][j] = s;
    }
  }
  return r;
}

// Inverse of a rigid transform: [R p]^-1 = [R^T  -R^T p].
Mat4 rigid_inverse(const Mat4& a) {
  Mat4 r;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r.m[i][j] = a.m[j][i];
  }
  for (int i = 0; i < 3; ++i) {
    r.m[i][3] = -(a.m[0][i] * a.m[0][3] + a.m[1][i] * a.m[1][3] + a.m[2][i] * a.m[2][3]);
  }
  return r;
}

constexpr double kD[6] = {Ur10Dh::d1, 0.0, 0.0, Ur10Dh::d4, Ur10Dh::d5, Ur10Dh::d6};
constexpr double kA[6] = {0.0, Ur10Dh::a2, Ur10Dh::a3, 0.0, 0.0, 0.0};
constexpr double kAlpha[6] = {kPi / 2, 0.0, 0.0, kPi / 2, -kPi / 2, 0.0};

// Standard DH: T_{i-1,i} = Rz(theta) Tz(d) Tx(a) Rx(alpha).
Mat4 dh(int i, double theta) {
  const double ct = std::cos(theta), st = std::sin(theta);
  const double ca = std::cos(kAlpha[i]), sa = std::sin(kAlpha[i]);
  Mat4 t;
  t.m[0][0] = ct; t.m[0][1] = -st * ca; t.m[0][2] = st * sa;  t.m[0][3] = kA[i] * ct;
  t.m[1][0] = st; t.m[1][1] = ct * ca;  t.m[1][2] = -ct * sa; t.m[1][3] = kA[i] * st;
  t.m[2][0] = 0;  t.m[2][1] = sa;       t.m[2][2] = ca;       t.m[2][3] = kD[i];
  return t;
}

// Fixed tool yaw in the base frame: the flange x axis points along -y of the base frame.
// The tool is a cylinder, so its yaw is free; with this choice theta6 = theta1 - pi, which
// stays within about +-1.5 rad over the table: continuous, far from the +-pi wrap.
constexpr double kToolYaw = -kPi / 2;

Mat4 tool_down_target(const Point3& p) {
  const double cy = std::cos(kToolYaw), sy = std::sin(kToolYaw);
  Mat4 t;
  // Columns: x6 = (cy, sy, 0), y6 = z6 x x6 = (sy, -cy, 0), z6 = (0, 0, -1).
  t.m[0][0] = cy; t.m[0][1] = sy;  t.m[0][2] = 0.0;  t.m[0][3] = p.x;
  t.m[1][0] = sy; t.m[1][1] = -cy; t.m[1][2] = 0.0;  t.m[1][3] = p.y;
  t.m[2][0] = 0;  t.m[2][1] = 0.0; t.m[2][2] = -1.0; t.m[2][3] = p.z;
  return t;
}

// Signs of Hawkins' three +- choices for the branch of SPEC section 2:
//   theta1 = atan2(p05y, p05x) + kShoulderSign * acos(d4 / r) + pi/2,
//   theta5 = kWristSign * acos(...) = -pi/2,  theta3 = kElbowSign * acos(...).
// Of the eight combinations only this one has theta5 = -pi/2, the elbow above the
// shoulder-wrist line, and the wrist-1 joint on the base side of the tool (so the arm
// reaches ~1.31 m with the tool down and covers the whole table): the UR "ready" pose
// family (theta2 < 0, theta3 > 0, theta4 ~ -pi/2 - theta2 - theta3, theta5 = -pi/2).
// SPEC calls it shoulder S=-1, wrist W=-1, elbow up; docs/twin.md maps the labels.
constexpr double kShoulderSign = 1.0;
constexpr double kWristSign = -1.0;
constexpr double kElbowSign = 1.0;

// theta1 lives in [0, 2pi): on this branch it is about pi (the shoulder turned away
// from the table, the negative a2 folding the upper arm back over it) and spans
// [1.6, 4.7] rad over the table, so this range never wraps.
double wrap_2pi(double a) {
  while (a >= 2 * kPi) a -= 2 * kPi;
  while (a < 0) a += 2 * kPi;
  return a;
}

double wrap_pi(double a) {
  while (a > kPi) a -= 2 * kPi;
  while (a <= -kPi) a += 2 * kPi;
  return a;
}

}  // namespace

ArmFrames ur10_forward(const JointAngles& q) {
  ArmFrames f;
  Mat4 t;
  f.origin[0] = {0.0, 0.0, 0.0};
  for (int i = 0; i < 6; ++i) {
    t = mul(t, dh(i, q[static_cast<size_t>(i)]));
    f.origin[static_cast<size_t>(i) + 1] = {t.m[0][3], t.m[1][3], t.m[2][3]};
  }
  f.tool_axis = {t.m[0][2], t.m[1][2], t.m[2][2]};
  return f;
}

Point3 flange_target(Vec2 tip) { return {tip.x - kBaseX, tip.y - kBaseY, kFlangeHeight}; }

Vec2 table_xy(const Point3& p) { return {p.x + kBaseX, p.y + kBaseY}; }

Vec2 ur10_tip(const JointAngles& q) { return table_xy(ur10_forward(q).origin[6]); }

namespace {

// The IK up to theta3: everything the reach margins and the full solution share.
struct Partial {
  double r = 0.0;      // horizontal distance of the wrist centre p05 from the base axis
  double theta1 = 0.0, theta5 = 0.0, theta6 = 0.0;
  Mat4 t14;
  double p13x = 0.0, p13y = 0.0, l = 0.0;  // shoulder-to-wrist-1 vector (frame 1) and length
};

// Returns false when theta1 does not exist (wrist centre within d4 of the base axis).
bool solve_partial(Vec2 tip, Partial* out) {
  const Point3 p = flange_target(tip);
  const Mat4 t06 = tool_down_target(p);
  // theta1 from the wrist centre p05 = p06 - d6 z6.
  const double p05x = p.x - Ur10Dh::d6 * t06.m[0][2];
  const double p05y = p.y - Ur10Dh::d6 * t06.m[1][2];
  out->r = std::hypot(p05x, p05y);
  if (!(out->r > Ur10Dh::d4)) return false;
  const double theta1 =
      std::atan2(p05y, p05x) + kShoulderSign * std::acos(Ur10Dh::d4 / out->r) + kPi / 2;
  const double s1 = std::sin(theta1), c1 = std::cos(theta1);
  // theta5 = W * acos((p06x s1 - p06y c1 - d4) / d6): the argument is 0 for the tool-down
  // pose (p06 and p05 share x, y), so theta5 = -pi/2 exactly up to rounding.
  double c5 = (p.x * s1 - p.y * c1 - Ur10Dh::d4) / Ur10Dh::d6;
  c5 = std::fmax(-1.0, std::fmin(1.0, c5));
  const double theta5 = kWristSign * std::acos(c5);
  const double s5 = std::sin(theta5);
  // theta6 from the base x and y axes seen from the flange (rows of R06).
  const double x60x = t06.m[0][0], x60y = t06.m[0][1];
  const double y60x = t06.m[1][0], y60y = t06.m[1][1];
  const double theta6 = std::atan2((-x60y * s1 + y60y * c1) / s5, (x60x * s1 - y60x * c1) / s5);
  // The remaining planar 3R chain (joints 2, 3, 4): T14 = T01^-1 T06 (T45 T56)^-1.
  const Mat4 t01 = dh(0, theta1);
  const Mat4 t45 = dh(4, theta5);
  const Mat4 t56 = dh(5, theta6);
  out->t14 = mul(mul(rigid_inverse(t01), t06), rigid_inverse(mul(t45, t56)));
  // P13 = T14 * (0, -d4, 0, 1) - origin; its z component is 0 by construction.
  out->p13x = out->t14.m[0][3] - Ur10Dh::d4 * out->t14.m[0][1];
  out->p13y = out->t14.m[1][3] - Ur10Dh::d4 * out->t14.m[1][1];
  out->l = std::hypot(out->p13x, out->p13y);
  out->theta1 = theta1;
  out->theta5 = theta5;
  out->theta6 = theta6;
  return true;
}

}  // namespace

ReachMargins ur10_reach_margins(Vec2 tip) {
  Partial part;
  ReachMargins m;
  const bool has_theta1 = solve_partial(tip, &part);
  m.inner = part.r - Ur10Dh::d4;
  if (!has_theta1) {
    m.outer = m.fold = -1.0;
    return m;
  }
  m.outer = std::fabs(Ur10Dh::a2) + std::fabs(Ur10Dh::a3) - part.l;
  m.fold = part.l - std::fabs(std::fabs(Ur10Dh::a2) - std::fabs(Ur10Dh::a3));
  return m;
}

Status ur10_inverse_tool_down(Vec2 tip, JointAngles* q) {
  if (!std::isfinite(tip.x) || !std::isfinite(tip.y)) {
    return Status(StatusCode::kNumerical, "ur10_inverse_tool_down: tip position is NaN or Inf");
  }
  Partial part;
  if (!solve_partial(tip, &part)) {
    return Status(StatusCode::kUnreachable,
                  "ur10_inverse_tool_down: tip closer to the base axis than the shoulder offset d4");
  }
  const double l2 = part.l * part.l;
  const double c3 = (l2 - Ur10Dh::a2 * Ur10Dh::a2 - Ur10Dh::a3 * Ur10Dh::a3) /
                    (2.0 * Ur10Dh::a2 * Ur10Dh::a3);
  if (!(c3 >= -1.0 && c3 <= 1.0)) {
    return Status(StatusCode::kUnreachable,
                  "ur10_inverse_tool_down: wrist out of reach of the upper arm and forearm");
  }
  const double theta3 = kElbowSign * std::acos(c3);
  const double theta2 =
      -std::atan2(part.p13y, -part.p13x) + std::asin(Ur10Dh::a3 * std::sin(theta3) / part.l);
  const Mat4 t13 = mul(dh(1, theta2), dh(2, theta3));
  const Mat4 t34 = mul(rigid_inverse(t13), part.t14);
  const double theta4 = std::atan2(t34.m[1][0], t34.m[0][0]);
  *q = {wrap_2pi(part.theta1), wrap_pi(theta2), wrap_pi(theta3),
        wrap_pi(theta4),       part.theta5,     wrap_pi(part.theta6)};
  return Status::ok();
}

}  // namespace sim
}  // namespace sf

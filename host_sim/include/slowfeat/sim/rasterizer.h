// Software rasterizer of the top-down camera (SPEC section 2): an orthographic projection of
// the square [-0.5, 0.5] x [-0.5, 0.5] m (the camera 1.8 m above the table looking down)
// onto 64 x 64 RGB pixels, uint8, HWC. Row 0 is y = +0.5 m (far edge), column 0 is
// x = -0.5 m (the robot's side); a pixel is 1/64 m = 1.5625 cm wide.
//
// Edges are anti-aliased by coverage: a pixel at signed distance s (metres, < 0 inside) from
// a shape's boundary is covered by clamp(0.5 - 64 s, 0, 1), the exact area fraction for a
// straight edge through the pixel along an axis. Deterministic: float arithmetic only, no
// threads, no state beyond the frame.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "slowfeat/sim/geometry.h"
#include "slowfeat/sim/ur10_kinematics.h"
#include "slowfeat/sim/vec2.h"

namespace sf {
namespace sim {

constexpr int kFrameSize = 64;
constexpr int kFrameChannels = 3;
constexpr size_t kFrameBytes = static_cast<size_t>(kFrameSize) * kFrameSize * kFrameChannels;
constexpr double kViewHalfWidth = 0.5;  // metres shown on each side of the table centre

using Frame = std::array<uint8_t, kFrameBytes>;

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
};
inline bool operator==(Rgb a, Rgb b) { return a.r == b.r && a.g == b.g && a.b == b.b; }

// The palette. The tip and the arm have G > 0, so no distractor colour (G = 0) equals them;
// the red obstacle lies inside the distractor colour box on purpose.
namespace colours {
constexpr Rgb kFloor{60, 60, 60};
constexpr Rgb kTable{200, 180, 140};
constexpr Rgb kObstacle{220, 0, 0};
constexpr Rgb kGoal{0, 200, 0};
constexpr Rgb kArm{150, 150, 150};
constexpr Rgb kTip{255, 200, 0};
}  // namespace colours

// Radii (metres) of the arm links as seen from above.
struct ArmLinkRadii {
  static constexpr double kUpperArm = 0.045;
  static constexpr double kForearm = 0.035;
  static constexpr double kWrist = 0.030;
};

// Pixel centre of (row, col) in the table frame.
Vec2 pixel_centre(int row, int col);

// Primitives: blend `colour` into the frame with coverage anti-aliasing.
void fill_disc(Frame* frame, Vec2 centre, double radius, Rgb colour);
void fill_capsule(Frame* frame, Vec2 a, Vec2 b, double radius, Rgb colour);
// The union of `count` convex polygons, blended once (no seams between pieces).
void fill_polygons(Frame* frame, const ConvexPolygon* polygons, int count, Rgb colour);
void fill_frame(Frame* frame, Rgb colour);

// What changes every step.
struct DynamicScene {
  Vec2 tip;
  std::array<Vec2, kNumDistractors> distractors{};
  std::array<Rgb, kNumDistractors> distractor_colours{};
  JointAngles joints{};  // the arm is drawn from forward kinematics of these
};

// Draws frames of one episode: the static layer (floor, table, goal, obstacle) once, then
// per step distractors, arm links (grey, from FK, projected straight down) and the tip.
// Drawing order follows height: the arm is above everything on the table, and the tip (the
// end of the tool, seen past the wrist) is drawn last so it is always visible.
class Rasterizer {
 public:
  void set_static_scene(const ObstacleShape& obstacle, Vec2 goal);
  void render(const DynamicScene& scene, Frame* out) const;
  const Frame& background() const { return background_; }

 private:
  Frame background_{};
};

// Draws the arm links of joint angles q (table frame) into the frame.
void draw_arm(Frame* frame, const JointAngles& q);

}  // namespace sim
}  // namespace sf

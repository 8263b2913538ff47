// World: the Box2D side of the twin. Top-down, zero gravity. The tip is a dynamic,
// fixed-rotation bullet disc whose velocity is set every step (a kinematic body would pass
// through static ones), so Box2D resolves each 2 cm move and the tip slides along walls and
// obstacles. Distractors are dynamic discs that bounce losslessly (restitution 1, friction
// 0, restitution threshold 0) off the table walls only: they pass under the tip and over the
// obstacle (collision filtering).
//
// Box2D polygons carry a skin of b2_polygonRadius (1 cm), and its continuous collision stops
// a moving body only when it comes within totalRadius - 3 * b2_linearSlop (1.5 cm) of a
// polygon's core (within a tolerance of 1.25 mm): a fast disc may end a step up to 6.25 mm
// inside the true geometry before the position solver pushes it back. Walls and obstacle are created with their true geometry
// and the tip's collision disc is kTipCollisionMargin (8 mm) larger than the drawn tip, so
// the true tip disc always stays outside the true geometry (by >= 1.75 mm; it rests about
// 1.3 cm away from it). libccd checks against the true geometry hold with that margin.
#pragma once

#include <array>
#include <memory>

#include "slowfeat/sim/config.h"
#include "slowfeat/sim/geometry.h"

class b2World;
class b2Body;

namespace sf {
namespace sim {

class World {
 public:
  // Seconds per environment step (Box2D needs a time; the moves are what matter).
  static constexpr float kTimeStep = 0.1f;
  // Extra radius of the tip's Box2D disc (see above).
  static constexpr double kTipCollisionMargin = 0.008;

  explicit World(const Config& config);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // Moves the tip by action (0..7: 2 cm in direction k*45 degrees, 8: stay) and the
  // distractors by one step. Throws std::invalid_argument for an action outside 0..8.
  void step(int action);

  Vec2 tip() const;
  Vec2 distractor(int i) const;
  Vec2 distractor_velocity(int i) const;  // m per step
  const ObstacleShape& obstacle() const { return obstacle_; }

 private:
  std::unique_ptr<b2World> world_;
  b2Body* tip_ = nullptr;
  std::array<b2Body*, kNumDistractors> distractors_{};
  std::array<float, kNumDistractors> distractor_speed_{};  // m/s, from the config
  ObstacleShape obstacle_;
};

}  // namespace sim
}  // namespace sf

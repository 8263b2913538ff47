// World: the moving parts of the twin. The tip moves exactly (tip_motion.h: a swept disc of
// the true radius that stops at contact with a table edge or the obstacle and slides along
// it, in double precision). Distractors are Box2D dynamic discs in a zero-gravity world
// that bounce losslessly (restitution 1, friction 0, restitution threshold 0) off the four
// table walls and nothing else: they pass under the tip and over the obstacle, so neither
// is a Box2D body.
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

  explicit World(const Config& config);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // Moves the tip by action (0..7: 2 cm in direction k*45 degrees, 8: stay) and the
  // distractors by one step. Throws std::invalid_argument for an action outside 0..8.
  void step(int action);

  Vec2 tip() const { return tip_; }
  Vec2 distractor(int i) const;
  Vec2 distractor_velocity(int i) const;  // m per step
  const ObstacleShape& obstacle() const { return obstacle_; }

 private:
  std::unique_ptr<b2World> world_;
  Vec2 tip_;
  std::array<b2Body*, kNumDistractors> distractors_{};
  std::array<float, kNumDistractors> distractor_speed_{};  // m/s, from the config
  ObstacleShape obstacle_;
};

}  // namespace sim
}  // namespace sf

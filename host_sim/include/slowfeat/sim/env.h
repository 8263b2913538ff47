// Env: the twin in the Gymnasium style (SPEC section 2).
//
//   sf::sim::Env env;
//   auto [obs, info] = env.reset(config, seed);
//   auto [obs, reward, terminated, truncated, info] = env.step(action);
//
// `obs` is a 64x64x3 uint8 HWC frame owned by the Env (valid until the next reset/step);
// `info` carries the high-level features (tip, goal, obstacle, six joint angles,
// D(tip, goal), D(tip, obstacle), path_blocked) and more. The seed selects the stream of
// distractor colours (drawn from Pcg32(config.distractor_colour_seed, seed)); everything
// else is fixed by the configuration, so config + seed -> identical frames and rewards.
// step() does no heap allocation after the first few steps of an episode.
#pragma once

#include <array>
#include <cstdint>
#include <memory>

#include "slowfeat/core/rng.h"
#include "slowfeat/sim/config.h"
#include "slowfeat/sim/rasterizer.h"
#include "slowfeat/sim/ur10_kinematics.h"

namespace sf {
namespace sim {

class World;

struct Info {
  int step = 0;                   // steps taken in this episode
  Vec2 tip;                       // tip centre (m)
  Vec2 goal;                      // goal centre (m)
  Vec2 obstacle;                  // obstacle area centroid (m)
  double obstacle_angle = 0.0;    // rad
  JointAngles joints{};           // UR10 joint angles theta1..theta6 (rad), IK of the tip
  double d_tip_goal = 0.0;        // ||tip - goal|| (m)
  double d_tip_obstacle = 0.0;    // ||tip - obstacle centroid|| (m), the reward's distance
  double clearance = 0.0;         // gap between the tip disc and the obstacle (m, b2Distance)
  bool path_blocked = false;      // tip disc swept along tip->goal hits the obstacle (libccd)
  std::array<Vec2, kNumDistractors> distractors{};  // centres (m)
};

struct ResetResult {
  const Frame& obs;
  const Info& info;
};

struct StepResult {
  const Frame& obs;
  double reward;
  bool terminated;  // the goal was reached (||tip - goal|| < 5 cm)
  bool truncated;   // the 200-step limit was hit without reaching the goal
  const Info& info;
};

class Env {
 public:
  Env();
  ~Env();
  Env(const Env&) = delete;
  Env& operator=(const Env&) = delete;

  // Validates the configuration (std::invalid_argument naming the field) and starts an episode.
  ResetResult reset(const Config& config, uint64_t seed);
  // Throws std::invalid_argument for an action outside 0..8 and std::logic_error when called
  // before reset() or after the episode ended.
  StepResult step(int action);

  const Frame& frame() const { return frame_; }
  const Info& info() const { return info_; }
  const Config& config() const { return config_; }
  bool done() const { return done_; }
  const ObstacleShape& obstacle() const;

 private:
  void observe();  // fills info_ from the world (except step) and renders frame_
  void draw_distractor_colours();

  std::unique_ptr<World> world_;
  Config config_;
  Rasterizer rasterizer_;
  DynamicScene scene_;
  Pcg32 colour_rng_;
  Frame frame_{};
  Info info_;
  bool done_ = true;
  bool started_ = false;
};

}  // namespace sim
}  // namespace sf

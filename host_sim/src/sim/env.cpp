// Gymnasium-style environment over World, the geometry queries and the Rasterizer.
#include "slowfeat/sim/env.h"

#include <stdexcept>
#include <string>

#include "slowfeat/sim/geometry.h"
#include "slowfeat/sim/world.h"

namespace sf {
namespace sim {

Env::Env() = default;
Env::~Env() = default;

const ObstacleShape& Env::obstacle() const {
  if (!world_) throw std::logic_error("Env::obstacle: reset() has not been called");
  return world_->obstacle();
}

void Env::draw_distractor_colours() {
  // Uniform in the box (0,0,0)-(255,0,255): G = 0, R and B uniform bytes.
  for (Rgb& c : scene_.distractor_colours) {
    c.r = static_cast<uint8_t>(colour_rng_.below(256));
    c.g = 0;
    c.b = static_cast<uint8_t>(colour_rng_.below(256));
  }
}

ResetResult Env::reset(const Config& config, uint64_t seed) {
  validate_config(config);
  config_ = config;
  world_ = std::make_unique<World>(config);
  colour_rng_ = Pcg32(config.distractor_colour_seed, seed);
  rasterizer_.set_static_scene(world_->obstacle(), config.goal);
  info_ = Info();
  info_.goal = config.goal;
  info_.obstacle = config.obstacle_position;
  info_.obstacle_angle = config.obstacle_angle;
  draw_distractor_colours();
  observe();
  done_ = false;
  started_ = true;
  return {frame_, info_};
}

void Env::observe() {
  const Vec2 tip = world_->tip();
  info_.tip = tip;
  for (int i = 0; i < kNumDistractors; ++i) {
    info_.distractors[static_cast<size_t>(i)] = world_->distractor(i);
  }
  const Status ik = ur10_inverse_tool_down(tip, &info_.joints);
  if (!ik.is_ok()) {
    // Every point of the table is reachable (tests/sim/ur10_kinematics_test.cpp).
    throw std::logic_error(std::string("Env: inverse kinematics failed at the tip: ") + ik.message());
  }
  info_.d_tip_goal = distance(tip, info_.goal);
  info_.d_tip_obstacle = distance(tip, info_.obstacle);
  const ObstacleShape& obstacle = world_->obstacle();
  info_.clearance = disc_clearance(tip, kTipRadius, obstacle);
  info_.path_blocked = capsule_intersects(tip, info_.goal, kTipRadius, obstacle);
  scene_.tip = tip;
  scene_.distractors = info_.distractors;
  scene_.joints = info_.joints;
  rasterizer_.render(scene_, &frame_);
}

StepResult Env::step(int action) {
  if (!started_) throw std::logic_error("Env::step: reset() has not been called");
  if (done_) throw std::logic_error("Env::step: the episode has ended; call reset()");
  if (action < 0 || action >= kNumActions) {
    throw std::invalid_argument("Env::step: action " + std::to_string(action) + " outside 0..8");
  }
  const RewardDistances before{info_.d_tip_goal, info_.d_tip_obstacle};
  world_->step(action);
  draw_distractor_colours();
  observe();
  ++info_.step;
  const RewardDistances after{info_.d_tip_goal, info_.d_tip_obstacle};
  const double r = reward(config_.task, before, after);
  const bool terminated = info_.d_tip_goal < kGoalReachedDistance;
  const bool truncated = !terminated && info_.step >= kMaxSteps;
  done_ = terminated || truncated;
  return {frame_, r, terminated, truncated, info_};
}

}  // namespace sim
}  // namespace sf

// Moving parts of the twin: the exact tip move and the Box2D distractors; see world.h.
#include "slowfeat/sim/world.h"

#include <box2d/box2d.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "slowfeat/sim/tip_motion.h"

namespace sf {
namespace sim {
namespace {

// Collision categories: distractors meet the walls only (not each other).
constexpr uint16 kWallBit = 0x1;
constexpr uint16 kDistractorBit = 0x2;

constexpr int kVelocityIterations = 8;
constexpr int kPositionIterations = 3;
constexpr double kWallThickness = 0.2;

b2Vec2 to_b2(Vec2 p) { return b2Vec2(static_cast<float>(p.x), static_cast<float>(p.y)); }

}  // namespace

World::World(const Config& config)
    : world_(std::make_unique<b2World>(b2Vec2(0.0f, 0.0f))),
      tip_(config.tip_start),
      obstacle_(make_obstacle(config.task, config.obstacle_position, config.obstacle_angle)) {
  // Distractors move forever: sleeping is never wanted.
  world_->SetAllowSleeping(false);

  // Four walls just outside the table edges (their inner faces are the edges).
  b2BodyDef static_def;
  b2Body* walls = world_->CreateBody(&static_def);
  const double hx = kTableHalfX, hy = kTableHalfY, t = kWallThickness;
  const Vec2 centres[4] = {{hx + t / 2, 0}, {-hx - t / 2, 0}, {0, hy + t / 2}, {0, -hy - t / 2}};
  const Vec2 halves[4] = {{t / 2, hy + t}, {t / 2, hy + t}, {hx + t, t / 2}, {hx + t, t / 2}};
  for (int i = 0; i < 4; ++i) {
    b2PolygonShape box;
    box.SetAsBox(static_cast<float>(halves[i].x), static_cast<float>(halves[i].y), to_b2(centres[i]), 0.0f);
    b2FixtureDef fd;
    fd.shape = &box;
    fd.friction = 0.0f;
    fd.restitution = 0.0f;
    fd.filter.categoryBits = kWallBit;
    fd.filter.maskBits = kDistractorBit;
    walls->CreateFixture(&fd);
  }

  // Distractors.
  for (int i = 0; i < kNumDistractors; ++i) {
    b2BodyDef def;
    def.type = b2_dynamicBody;
    def.fixedRotation = true;
    def.position = to_b2(config.distractor_position[static_cast<size_t>(i)]);
    def.linearVelocity = to_b2((1.0 / kTimeStep) * config.distractor_velocity[static_cast<size_t>(i)]);
    b2Body* body = world_->CreateBody(&def);
    b2CircleShape shape;
    shape.m_radius = static_cast<float>(kDistractorRadius);
    b2FixtureDef fd;
    fd.shape = &shape;
    fd.density = 1.0f;
    fd.friction = 0.0f;
    fd.restitution = 1.0f;
    fd.restitutionThreshold = 0.0f;  // bounce at any speed
    fd.filter.categoryBits = kDistractorBit;
    fd.filter.maskBits = kWallBit;
    body->CreateFixture(&fd);
    distractors_[static_cast<size_t>(i)] = body;
    distractor_speed_[static_cast<size_t>(i)] = def.linearVelocity.Length();
  }
}

World::~World() = default;

void World::step(int action) {
  if (action < 0 || action >= kNumActions) {
    throw std::invalid_argument("World::step: action " + std::to_string(action) +
                                " outside 0..8");
  }
  tip_ = move_tip(tip_, kStepLength * action_direction(action), obstacle_);
  // Keep the distractors' speeds exactly constant: the solver's float rounding at a bounce
  // would otherwise let them drift over thousands of steps.
  for (size_t i = 0; i < distractors_.size(); ++i) {
    const b2Vec2 u = distractors_[i]->GetLinearVelocity();
    const float n = u.Length();
    if (n > 0.0f) distractors_[i]->SetLinearVelocity((distractor_speed_[i] / n) * u);
  }
  world_->Step(kTimeStep, kVelocityIterations, kPositionIterations);
}

Vec2 World::distractor(int i) const {
  const b2Vec2 p = distractors_[static_cast<size_t>(i)]->GetPosition();
  return {p.x, p.y};
}

Vec2 World::distractor_velocity(int i) const {
  const b2Vec2 v = distractors_[static_cast<size_t>(i)]->GetLinearVelocity();
  return {v.x * kTimeStep, v.y * kTimeStep};
}

}  // namespace sim
}  // namespace sf

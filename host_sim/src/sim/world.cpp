// Box2D world of the twin; see world.h.
#include "slowfeat/sim/world.h"

#include <box2d/box2d.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace sf {
namespace sim {
namespace {

// Collision categories: the tip meets walls and obstacle; distractors meet walls only.
constexpr uint16 kWallBit = 0x1;
constexpr uint16 kObstacleBit = 0x2;
constexpr uint16 kTipBit = 0x4;
constexpr uint16 kDistractorBit = 0x8;

constexpr int kVelocityIterations = 8;
constexpr int kPositionIterations = 3;
constexpr double kWallThickness = 0.2;

b2Vec2 to_b2(Vec2 p) { return b2Vec2(static_cast<float>(p.x), static_cast<float>(p.y)); }

}  // namespace

World::World(const Config& config)
    : world_(std::make_unique<b2World>(b2Vec2(0.0f, 0.0f))),
      obstacle_(make_obstacle(config.task, config.obstacle_position, config.obstacle_angle)) {
  // Velocities are set every step and distractors move forever: sleeping would only
  // freeze the tip after a run of no-ops.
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
    fd.filter.maskBits = kTipBit | kDistractorBit;
    walls->CreateFixture(&fd);
  }

  // The obstacle: one static body, one fixture per convex piece (true geometry).
  b2Body* obstacle = world_->CreateBody(&static_def);
  for (int i = 0; i < obstacle_.count; ++i) {
    const ConvexPolygon& p = obstacle_.piece[static_cast<size_t>(i)];
    b2Vec2 v[ConvexPolygon::kMaxVertices];
    for (int k = 0; k < p.count; ++k) v[k] = to_b2(p.v[static_cast<size_t>(k)]);
    b2PolygonShape shape;
    shape.Set(v, p.count);
    b2FixtureDef fd;
    fd.shape = &shape;
    fd.friction = 0.0f;
    fd.filter.categoryBits = kObstacleBit;
    fd.filter.maskBits = kTipBit;
    obstacle->CreateFixture(&fd);
  }

  // The tip.
  b2BodyDef tip_def;
  tip_def.type = b2_dynamicBody;
  tip_def.fixedRotation = true;
  tip_def.bullet = true;
  tip_def.position = to_b2(config.tip_start);
  tip_ = world_->CreateBody(&tip_def);
  b2CircleShape tip_shape;
  tip_shape.m_radius = static_cast<float>(kTipRadius + kTipCollisionMargin);
  b2FixtureDef tip_fd;
  tip_fd.shape = &tip_shape;
  tip_fd.density = 1.0f;
  tip_fd.friction = 0.0f;  // slide along obstacles
  tip_fd.restitution = 0.0f;
  tip_fd.filter.categoryBits = kTipBit;
  tip_fd.filter.maskBits = kWallBit | kObstacleBit;
  tip_->CreateFixture(&tip_fd);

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
  const Vec2 v = (kStepLength / kTimeStep) * action_direction(action);
  tip_->SetLinearVelocity(to_b2(v));
  // Keep the distractors' speeds exactly constant: the solver's float rounding at a bounce
  // would otherwise let them drift over thousands of steps.
  for (size_t i = 0; i < distractors_.size(); ++i) {
    const b2Vec2 u = distractors_[i]->GetLinearVelocity();
    const float n = u.Length();
    if (n > 0.0f) distractors_[i]->SetLinearVelocity((distractor_speed_[i] / n) * u);
  }
  world_->Step(kTimeStep, kVelocityIterations, kPositionIterations);
}

Vec2 World::tip() const {
  const b2Vec2 p = tip_->GetPosition();
  return {p.x, p.y};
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

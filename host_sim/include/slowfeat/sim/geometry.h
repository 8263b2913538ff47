// Exact geometry of the twin: the obstacle as convex pieces, libccd intersection queries
// (path_blocked, penetration), Box2D b2Distance clearances and an exact double-precision
// point-polygon distance (for the tip's motion, tip_motion.h). libccd 2.1 answers
// "do these intersect?" but has no separation distance, hence b2Distance for clearances.
#pragma once

#include <array>

#include "slowfeat/sim/task.h"
#include "slowfeat/sim/vec2.h"

namespace sf {
namespace sim {

// A convex polygon in the table frame, counter-clockwise.
struct ConvexPolygon {
  static constexpr int kMaxVertices = 4;
  std::array<Vec2, kMaxVertices> v{};
  int count = 0;
};

// The obstacle of a task as disjoint convex pieces (the true shape, no Box2D skin).
struct ObstacleShape {
  static constexpr int kMaxPieces = 2;
  std::array<ConvexPolygon, kMaxPieces> piece{};
  int count = 0;
  Vec2 centroid;  // area centroid (the x_obstacle of the reward and of the features)
  double area = 0.0;
};

// The obstacle of `task` with its area centroid at `centroid`, rotated by `angle` radians
// about it. Primary: a 30 x 8 cm rectangle. Secondary: an L of a 30 x 8 cm bar and a
// 20 x 8 cm bar sharing their corner square (pieces: the long bar and the 12 cm rest).
ObstacleShape make_obstacle(Task task, Vec2 centroid, double angle);

// The same pieces in the obstacle's local frame (centroid at the origin, angle 0).
ObstacleShape make_obstacle_local(Task task);

// Does the disc of `radius` swept from a to b (a capsule) intersect the polygon? libccd GJK.
bool capsule_intersects(Vec2 a, Vec2 b, double radius, const ConvexPolygon& polygon);
bool capsule_intersects(Vec2 a, Vec2 b, double radius, const ObstacleShape& obstacle);
inline bool disc_intersects(Vec2 centre, double radius, const ObstacleShape& obstacle) {
  return capsule_intersects(centre, centre, radius, obstacle);
}

// Penetration depth (metres) of a disc into the obstacle (libccd MPR), 0 when they do not
// intersect. For tests and diagnostics.
double disc_penetration_depth(Vec2 centre, double radius, const ObstacleShape& obstacle);

// Gap between the disc's boundary and the obstacle (Box2D b2Distance with the radius
// handled explicitly); 0 when they touch or overlap.
double disc_clearance(Vec2 centre, double radius, const ObstacleShape& obstacle);

// Is `p` inside the polygon (boundary counts as inside)?
bool contains(const ConvexPolygon& polygon, Vec2 p);

// Exact distance (double precision) from `p` to the polygon, 0 inside or on it; the
// polygon's point closest to `p` goes to `*closest` unless it is null.
double distance_to_polygon(Vec2 p, const ConvexPolygon& polygon, Vec2* closest);

}  // namespace sim
}  // namespace sf

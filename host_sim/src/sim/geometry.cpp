// Obstacle pieces, libccd intersection and Box2D distance queries.
#include "slowfeat/sim/geometry.h"

#include <box2d/b2_distance.h>
#include <ccd/ccd.h>
#include <ccd/vec3.h>

#include <cmath>

namespace sf {
namespace sim {
namespace {

ConvexPolygon box(double x0, double y0, double x1, double y1) {
  ConvexPolygon p;
  p.v = {Vec2{x0, y0}, Vec2{x1, y0}, Vec2{x1, y1}, Vec2{x0, y1}};
  p.count = 4;
  return p;
}

double polygon_area(const ConvexPolygon& p, Vec2* centroid) {
  double a = 0.0, cx = 0.0, cy = 0.0;
  for (int i = 0; i < p.count; ++i) {
    const Vec2 u = p.v[static_cast<size_t>(i)];
    const Vec2 w = p.v[static_cast<size_t>((i + 1) % p.count)];
    const double cross = u.x * w.y - w.x * u.y;
    a += cross;
    cx += (u.x + w.x) * cross;
    cy += (u.y + w.y) * cross;
  }
  a *= 0.5;
  *centroid = {cx / (6.0 * a), cy / (6.0 * a)};
  return a;
}

// libccd works in 3-D. A polygon becomes a prism z in [-1, 1]; a capsule is the Minkowski
// sum of a segment in the z = 0 plane and a ball. Their 3-D intersection is equivalent to
// the 2-D one because the prism is uniform in z and the capsule's widest section is z = 0.
struct CcdPrism {
  const ConvexPolygon* polygon;
};
struct CcdCapsule {
  Vec2 a, b;
  double radius;
};

void prism_support(const void* obj, const ccd_vec3_t* dir, ccd_vec3_t* out) {
  const ConvexPolygon& p = *static_cast<const CcdPrism*>(obj)->polygon;
  int best = 0;
  double best_dot = -INFINITY;
  for (int i = 0; i < p.count; ++i) {
    const Vec2 v = p.v[static_cast<size_t>(i)];
    const double d = v.x * dir->v[0] + v.y * dir->v[1];
    if (d > best_dot) {
      best_dot = d;
      best = i;
    }
  }
  const Vec2 v = p.v[static_cast<size_t>(best)];
  ccdVec3Set(out, v.x, v.y, dir->v[2] >= 0 ? 1.0 : -1.0);
}

void prism_center(const void* obj, ccd_vec3_t* out) {
  const ConvexPolygon& p = *static_cast<const CcdPrism*>(obj)->polygon;
  double x = 0, y = 0;
  for (int i = 0; i < p.count; ++i) {
    x += p.v[static_cast<size_t>(i)].x;
    y += p.v[static_cast<size_t>(i)].y;
  }
  ccdVec3Set(out, x / p.count, y / p.count, 0.0);
}

void capsule_support(const void* obj, const ccd_vec3_t* dir, ccd_vec3_t* out) {
  const CcdCapsule& c = *static_cast<const CcdCapsule*>(obj);
  const double da = c.a.x * dir->v[0] + c.a.y * dir->v[1];
  const double db = c.b.x * dir->v[0] + c.b.y * dir->v[1];
  const Vec2 e = da >= db ? c.a : c.b;
  const double n = std::sqrt(dir->v[0] * dir->v[0] + dir->v[1] * dir->v[1] + dir->v[2] * dir->v[2]);
  const double s = n > 0 ? c.radius / n : 0.0;
  ccdVec3Set(out, e.x + s * dir->v[0], e.y + s * dir->v[1], s * dir->v[2]);
}

void capsule_center(const void* obj, ccd_vec3_t* out) {
  const CcdCapsule& c = *static_cast<const CcdCapsule*>(obj);
  ccdVec3Set(out, 0.5 * (c.a.x + c.b.x), 0.5 * (c.a.y + c.b.y), 0.0);
}

ccd_t make_ccd() {
  ccd_t ccd;
  CCD_INIT(&ccd);
  ccd.support1 = capsule_support;
  ccd.support2 = prism_support;
  ccd.center1 = capsule_center;
  ccd.center2 = prism_center;
  ccd.max_iterations = 100;
  ccd.mpr_tolerance = 1e-9;
  return ccd;
}

}  // namespace

ObstacleShape make_obstacle_local(Task task) {
  ObstacleShape s;
  if (task == Task::kPrimary) {
    s.piece[0] = box(-0.15, -0.04, 0.15, 0.04);
    s.count = 1;
  } else {
    // Long bar [0, 0.30] x [0, 0.08]; short bar [0, 0.08] x [0, 0.20] minus the shared
    // corner square, i.e. [0, 0.08] x [0.08, 0.20]. Disjoint pieces keep the area exact.
    s.piece[0] = box(0.0, 0.0, 0.30, 0.08);
    s.piece[1] = box(0.0, 0.08, 0.08, 0.20);
    s.count = 2;
  }
  double area = 0.0;
  Vec2 weighted;
  for (int i = 0; i < s.count; ++i) {
    Vec2 c;
    const double a = polygon_area(s.piece[static_cast<size_t>(i)], &c);
    area += a;
    weighted = weighted + a * c;
  }
  const Vec2 centroid = (1.0 / area) * weighted;
  for (int i = 0; i < s.count; ++i) {
    ConvexPolygon& p = s.piece[static_cast<size_t>(i)];
    for (int k = 0; k < p.count; ++k) p.v[static_cast<size_t>(k)] = p.v[static_cast<size_t>(k)] - centroid;
  }
  s.area = area;
  s.centroid = {0.0, 0.0};
  return s;
}

ObstacleShape make_obstacle(Task task, Vec2 centroid, double angle) {
  ObstacleShape s = make_obstacle_local(task);
  for (int i = 0; i < s.count; ++i) {
    ConvexPolygon& p = s.piece[static_cast<size_t>(i)];
    for (int k = 0; k < p.count; ++k) {
      p.v[static_cast<size_t>(k)] = centroid + rotate(p.v[static_cast<size_t>(k)], angle);
    }
  }
  s.centroid = centroid;
  return s;
}

bool capsule_intersects(Vec2 a, Vec2 b, double radius, const ConvexPolygon& polygon) {
  static const ccd_t ccd = make_ccd();
  const CcdCapsule capsule{a, b, radius};
  const CcdPrism prism{&polygon};
  return ccdGJKIntersect(&capsule, &prism, &ccd) != 0;
}

bool capsule_intersects(Vec2 a, Vec2 b, double radius, const ObstacleShape& obstacle) {
  for (int i = 0; i < obstacle.count; ++i) {
    if (capsule_intersects(a, b, radius, obstacle.piece[static_cast<size_t>(i)])) return true;
  }
  return false;
}

double disc_penetration_depth(Vec2 centre, double radius, const ObstacleShape& obstacle) {
  static const ccd_t ccd = make_ccd();
  double deepest = 0.0;
  for (int i = 0; i < obstacle.count; ++i) {
    const CcdCapsule disc{centre, centre, radius};
    const CcdPrism prism{&obstacle.piece[static_cast<size_t>(i)]};
    ccd_real_t depth = 0;
    ccd_vec3_t dir, pos;
    if (ccdMPRPenetration(&disc, &prism, &ccd, &depth, &dir, &pos) == 0) {
      deepest = std::fmax(deepest, depth);
    }
  }
  return deepest;
}

double disc_clearance(Vec2 centre, double radius, const ObstacleShape& obstacle) {
  double best = INFINITY;
  const b2Vec2 point(static_cast<float>(centre.x), static_cast<float>(centre.y));
  for (int i = 0; i < obstacle.count; ++i) {
    const ConvexPolygon& p = obstacle.piece[static_cast<size_t>(i)];
    b2Vec2 vertices[ConvexPolygon::kMaxVertices];
    for (int k = 0; k < p.count; ++k) {
      vertices[k].Set(static_cast<float>(p.v[static_cast<size_t>(k)].x),
                      static_cast<float>(p.v[static_cast<size_t>(k)].y));
    }
    b2DistanceInput input;
    input.proxyA.Set(&point, 1, 0.0f);
    input.proxyB.Set(vertices, p.count, 0.0f);
    input.transformA.SetIdentity();
    input.transformB.SetIdentity();
    input.useRadii = false;  // radii handled here: the proxies are the bare point and polygon
    b2SimplexCache cache;
    cache.count = 0;
    b2DistanceOutput output;
    b2Distance(&output, &cache, &input);
    // b2Distance works in float (~1e-7 m here) and reports 0 for a point inside.
    best = std::fmin(best, static_cast<double>(output.distance));
  }
  return std::fmax(best - radius, 0.0);
}

bool contains(const ConvexPolygon& polygon, Vec2 p) {
  for (int i = 0; i < polygon.count; ++i) {
    const Vec2 u = polygon.v[static_cast<size_t>(i)];
    const Vec2 w = polygon.v[static_cast<size_t>((i + 1) % polygon.count)];
    if ((w.x - u.x) * (p.y - u.y) - (w.y - u.y) * (p.x - u.x) < 0) return false;
  }
  return true;
}

double distance_to_polygon(Vec2 p, const ConvexPolygon& polygon, Vec2* closest) {
  if (contains(polygon, p)) {
    if (closest != nullptr) *closest = p;
    return 0.0;
  }
  double best = INFINITY;
  for (int i = 0; i < polygon.count; ++i) {
    const Vec2 a = polygon.v[static_cast<size_t>(i)];
    const Vec2 e = polygon.v[static_cast<size_t>((i + 1) % polygon.count)] - a;
    const double u = std::fmin(std::fmax(dot(p - a, e) / dot(e, e), 0.0), 1.0);
    const Vec2 q = a + u * e;
    const double d = distance(p, q);
    if (d < best) {
      best = d;
      if (closest != nullptr) *closest = q;
    }
  }
  return best;
}

}  // namespace sim
}  // namespace sf

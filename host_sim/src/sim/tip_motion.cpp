// Swept-disc motion of the tip with stop-and-slide contacts; see tip_motion.h.
//
// The tip may touch two kinds of convex surfaces: the four table edges (the centre must stay
// kTipRadius inside each) and the convex obstacle pieces (the centre must stay kTipRadius
// away from each). For a convex set the distance to it is convex along any straight line, so
// "the first time the centre comes within R" is a well-defined entry time: for a half-plane
// a linear equation; for a polygon the first entry into its Minkowski sum with a disc of
// radius R, which is the earliest of the entries into the discs around its vertices and of
// the crossings of its edges offset outwards by R (those pieces cover the sum's boundary).
#include "slowfeat/sim/tip_motion.h"

#include <cmath>

namespace sf {
namespace sim {
namespace {

constexpr double kNever = INFINITY;
// A rest of a move shorter than this (metres) is rounding, not motion.
constexpr double kNegligibleMove = 1e-15;

// First t >= 0 at which p + t d comes within R of c, for p farther than R from c.
double circle_entry(Vec2 p, Vec2 d, Vec2 c, double r) {
  const Vec2 w = p - c;
  const double b = dot(w, d);
  if (b >= 0.0) return kNever;  // moving away or tangentially
  const double a = dot(d, d);
  const double cc = dot(w, w) - r * r;
  const double disc = b * b - a * cc;
  if (disc < 0.0) return kNever;  // passes by
  return cc / (-b + std::sqrt(disc));  // the smaller root, free of cancellation
}

// First t >= 0 at which p + t d crosses the edge a -> b of a counter-clockwise polygon offset
// outwards by r (within the edge's span), coming from outside; kNever otherwise.
double offset_edge_entry(Vec2 p, Vec2 d, Vec2 a, Vec2 b, double r) {
  const Vec2 e = b - a;
  const double len = norm(e);
  const Vec2 outward{e.y / len, -e.x / len};
  const double s = dot(outward, p - a);  // signed distance from the edge's line
  const double rate = dot(outward, d);
  if (rate >= 0.0) return kNever;
  if (s <= r) {
    // On the outer side but not beyond the offset line: within the span, only by rounding
    // of a point that is (by the caller's exact distance) just farther than r, so it touches
    // now; beside the span a vertex disc decides. A point on the inner side of the edge's
    // line (s < 0, outside the polygon past another edge) never crosses this offset edge.
    const double u0 = dot(p - a, e);
    return s >= 0.0 && u0 >= 0.0 && u0 <= len * len ? 0.0 : kNever;
  }
  const double t = (s - r) / -rate;
  const double u = dot((p + t * d) - a, e);
  if (u < 0.0 || u > len * len) return kNever;  // beside the edge: a vertex disc decides
  return t;
}

// A surface the tip disc may touch. `clearance` is the gap between the disc (centre q) and the
// surface; `entry` the first t >= 0 at which the gap along p + t d falls to `gap` (0 if it
// already is at or below it); `normal` the unit direction in which the gap grows fastest.
class TableEdge {
 public:
  // The table side dot(inward, q) = -half_width (x = +0.40: inward (-1, 0), half width 0.40).
  TableEdge(Vec2 inward, double half_width) : inward_(inward), half_width_(half_width) {}
  double clearance(Vec2 q) const { return dot(inward_, q) + half_width_ - kTipRadius; }
  double entry(Vec2 p, Vec2 d, double gap) const {
    const double c0 = clearance(p);
    if (c0 <= gap) return 0.0;
    const double rate = dot(inward_, d);
    return rate < 0.0 ? (c0 - gap) / -rate : kNever;
  }
  Vec2 normal(Vec2) const { return inward_; }

 private:
  Vec2 inward_;
  double half_width_;
};

class ObstaclePiece {
 public:
  explicit ObstaclePiece(const ConvexPolygon& polygon) : polygon_(polygon) {}
  double clearance(Vec2 q) const { return distance_to_polygon(q, polygon_, nullptr) - kTipRadius; }
  double entry(Vec2 p, Vec2 d, double gap) const {
    const double r = kTipRadius + gap;
    if (distance_to_polygon(p, polygon_, nullptr) <= r) return 0.0;
    double t = kNever;
    for (int i = 0; i < polygon_.count; ++i) {
      const Vec2 a = polygon_.v[static_cast<size_t>(i)];
      const Vec2 b = polygon_.v[static_cast<size_t>((i + 1) % polygon_.count)];
      t = std::fmin(t, circle_entry(p, d, a, r));
      t = std::fmin(t, offset_edge_entry(p, d, a, b, r));
    }
    return t;
  }
  Vec2 normal(Vec2 q) const {
    Vec2 closest;
    const double dist = distance_to_polygon(q, polygon_, &closest);
    return (1.0 / dist) * (q - closest);
  }

 private:
  const ConvexPolygon& polygon_;
};

// The earliest contact of the move p -> p + d: the stop parameter and the contact normal.
struct Contact {
  double t = kNever;
  Vec2 normal;
};

// Does the move collide with `surface`, and if so is it earlier than `*first`? The move
// collides when it would bring the disc closer than kCollisionGap (or, for a disc that
// starts closer than that, closer than it starts by more than the rounding slack); it then
// stops where the gap is kContactGap (at once if the gap is already smaller).
template <class Surface>
void earliest_contact(const Surface& surface, Vec2 p, Vec2 d, Contact* first) {
  const double c0 = surface.clearance(p);
  if (c0 - TipMotion::kContactGap > norm(d)) return;  // out of reach of this move
  const double collision_gap = std::fmin(TipMotion::kCollisionGap, c0 - TipMotion::kRoundingSlack);
  const double t_collision = surface.entry(p, d, collision_gap);
  if (t_collision > 1.0) return;
  // Never later than the collision, even where rounding puts the two gaps' entries apart.
  const double t = std::fmin(surface.entry(p, d, TipMotion::kContactGap), t_collision);
  if (t < first->t) {
    first->t = t;
    first->normal = surface.normal(p + t * d);
  }
}

}  // namespace

Vec2 move_tip(Vec2 from, Vec2 d, const ObstacleShape& obstacle) {
  const TableEdge edges[4] = {{{-1.0, 0.0}, kTableHalfX},
                              {{1.0, 0.0}, kTableHalfX},
                              {{0.0, -1.0}, kTableHalfY},
                              {{0.0, 1.0}, kTableHalfY}};
  Vec2 p = from;
  Vec2 rest = d;
  for (int k = 0; k < TipMotion::kMaxContacts; ++k) {
    if (norm(rest) < kNegligibleMove) return p;
    Contact first;
    for (const TableEdge& edge : edges) earliest_contact(edge, p, rest, &first);
    for (int i = 0; i < obstacle.count; ++i) {
      earliest_contact(ObstaclePiece(obstacle.piece[static_cast<size_t>(i)]), p, rest, &first);
    }
    if (first.t > 1.0) return p + rest;  // free to the end
    p = p + first.t * rest;
    rest = (1.0 - first.t) * rest;
    // Slide: drop the part of the rest that points into the surface.
    const double into = dot(rest, first.normal);
    if (into < 0.0) rest = rest - into * first.normal;
  }
  // Contacts left: the tip is wedged (an inner corner); it stays at the last contact.
  return p;
}

}  // namespace sim
}  // namespace sf

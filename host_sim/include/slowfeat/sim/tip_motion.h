// Exact motion of the tip disc (SPEC section 2: a move never passes through an obstacle or a
// table edge; the tip stops at contact and slides the rest of the step along the contact
// tangent; no step is longer than the action's move). Our own 2-D geometry in double
// precision, no physics engine: Box2D's polygon skin and position solver would stop the tip
// short of the true geometry and later push it out, up to 1 cm in one step.
//
// A move is a swept disc of the true tip radius: the centre travels the segment
// p -> p + d until the disc would touch a table edge or an obstacle piece (time of impact
// of a point against the piece's Minkowski sum with the disc: offset edges and vertex
// circles), stops kContactGap before contact, and continues with the rest of the move
// projected onto the contact tangent, against all surfaces again, at most kMaxContacts
// times per move. Every part of the path is a straight segment no longer than what was
// left of d, so a move never ends farther than |d| from where it began.
#pragma once

#include "slowfeat/sim/geometry.h"
#include "slowfeat/sim/vec2.h"

namespace sf {
namespace sim {

struct TipMotion {
  // The tip stops this far (metres) from contact with a surface, so that no floating-point
  // rounding of the stop point can report an overlap.
  static constexpr double kContactGap = 1e-7;
  // A move counts as a collision with a surface only if it would come closer than this to
  // it (half the contact gap: a slide along a surface the tip rests on, which keeps the
  // gap up to rounding, is not a collision with it).
  static constexpr double kCollisionGap = 0.5 * kContactGap;
  // A tip that starts a move closer than kCollisionGap (a configuration may start it
  // touching an edge) is blocked only by a move that would bring it closer by more than this
  // rounding allowance; it may always slide along or leave the surface.
  static constexpr double kRoundingSlack = 1e-12;
  // Contacts resolved in one move. Sliding into a second surface that blocks the slide (an
  // inner corner) makes the remaining contacts zero-length: the tip stays in the corner.
  static constexpr int kMaxContacts = 6;
};

// Where the tip centre `from` ends after the move `d` (metres) on the table with `obstacle`.
// The tip disc has radius kTipRadius; `from` must be a free position (the disc on the table
// and off the obstacle).
Vec2 move_tip(Vec2 from, Vec2 d, const ObstacleShape& obstacle);

}  // namespace sim
}  // namespace sf

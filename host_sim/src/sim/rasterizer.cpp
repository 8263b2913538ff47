// Coverage-anti-aliased rasterizer; see rasterizer.h.
#include "slowfeat/sim/rasterizer.h"

#include <algorithm>
#include <cmath>

namespace sf {
namespace sim {
namespace {

constexpr float kPixelsPerMetre = kFrameSize / (2.0f * static_cast<float>(kViewHalfWidth));
constexpr float kPixel = 1.0f / kPixelsPerMetre;

struct Box {
  int r0, r1, c0, c1;  // inclusive rows/cols
  bool empty() const { return r0 > r1 || c0 > c1; }
};

// Pixels whose centres lie within [min, max] (metres) plus one pixel of anti-aliasing.
Box pixel_box(float xmin, float xmax, float ymin, float ymax) {
  const float h = static_cast<float>(kViewHalfWidth);
  Box b;
  b.c0 = std::max(0, static_cast<int>(std::floor((xmin + h) * kPixelsPerMetre - 1.0f)));
  b.c1 = std::min(kFrameSize - 1, static_cast<int>(std::ceil((xmax + h) * kPixelsPerMetre)));
  b.r0 = std::max(0, static_cast<int>(std::floor((h - ymax) * kPixelsPerMetre - 1.0f)));
  b.r1 = std::min(kFrameSize - 1, static_cast<int>(std::ceil((h - ymin) * kPixelsPerMetre)));
  return b;
}

inline float px_x(int col) { return -static_cast<float>(kViewHalfWidth) + (static_cast<float>(col) + 0.5f) * kPixel; }
inline float px_y(int row) { return static_cast<float>(kViewHalfWidth) - (static_cast<float>(row) + 0.5f) * kPixel; }

inline void blend(uint8_t* p, Rgb c, float coverage) {
  if (coverage <= 0.0f) return;
  if (coverage >= 1.0f) {
    p[0] = c.r;
    p[1] = c.g;
    p[2] = c.b;
    return;
  }
  p[0] = static_cast<uint8_t>(static_cast<float>(p[0]) + (static_cast<float>(c.r) - static_cast<float>(p[0])) * coverage + 0.5f);
  p[1] = static_cast<uint8_t>(static_cast<float>(p[1]) + (static_cast<float>(c.g) - static_cast<float>(p[1])) * coverage + 0.5f);
  p[2] = static_cast<uint8_t>(static_cast<float>(p[2]) + (static_cast<float>(c.b) - static_cast<float>(p[2])) * coverage + 0.5f);
}

// Coverage of a pixel whose centre is at signed distance sd (metres) from the boundary.
inline float coverage(float sd) { return std::min(1.0f, std::max(0.0f, 0.5f - sd * kPixelsPerMetre)); }

inline uint8_t* pixel(Frame* f, int row, int col) {
  return f->data() + (static_cast<size_t>(row) * kFrameSize + static_cast<size_t>(col)) * kFrameChannels;
}

}  // namespace

Vec2 pixel_centre(int row, int col) { return {px_x(col), px_y(row)}; }

void fill_frame(Frame* frame, Rgb colour) {
  for (size_t i = 0; i < kFrameBytes; i += 3) {
    (*frame)[i] = colour.r;
    (*frame)[i + 1] = colour.g;
    (*frame)[i + 2] = colour.b;
  }
}

void fill_disc(Frame* frame, Vec2 centre, double radius, Rgb colour) {
  const float cx = static_cast<float>(centre.x), cy = static_cast<float>(centre.y);
  const float r = static_cast<float>(radius);
  const Box b = pixel_box(cx - r, cx + r, cy - r, cy + r);
  for (int row = b.r0; row <= b.r1; ++row) {
    const float dy = px_y(row) - cy;
    for (int col = b.c0; col <= b.c1; ++col) {
      const float dx = px_x(col) - cx;
      blend(pixel(frame, row, col), colour, coverage(std::sqrt(dx * dx + dy * dy) - r));
    }
  }
}

void fill_capsule(Frame* frame, Vec2 a, Vec2 b, double radius, Rgb colour) {
  const float ax = static_cast<float>(a.x), ay = static_cast<float>(a.y);
  const float ex = static_cast<float>(b.x) - ax, ey = static_cast<float>(b.y) - ay;
  const float len2 = ex * ex + ey * ey;
  const float inv_len2 = len2 > 0.0f ? 1.0f / len2 : 0.0f;
  const float r = static_cast<float>(radius);
  const Box box = pixel_box(std::min(ax, ax + ex) - r, std::max(ax, ax + ex) + r,
                            std::min(ay, ay + ey) - r, std::max(ay, ay + ey) + r);
  for (int row = box.r0; row <= box.r1; ++row) {
    const float py = px_y(row) - ay;
    for (int col = box.c0; col <= box.c1; ++col) {
      const float px = px_x(col) - ax;
      const float t = std::min(1.0f, std::max(0.0f, (px * ex + py * ey) * inv_len2));
      const float dx = px - t * ex, dy = py - t * ey;
      blend(pixel(frame, row, col), colour, coverage(std::sqrt(dx * dx + dy * dy) - r));
    }
  }
}

void fill_polygons(Frame* frame, const ConvexPolygon* polygons, int count, Rgb colour) {
  // Edge lines n.p <= d per piece (outward unit normals), in float.
  struct Edge {
    float nx, ny, d;
  };
  Edge edges[ObstacleShape::kMaxPieces * ConvexPolygon::kMaxVertices];
  int edge_count[ObstacleShape::kMaxPieces] = {};
  count = std::min(count, ObstacleShape::kMaxPieces);
  float xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY;
  for (int i = 0; i < count; ++i) {
    const ConvexPolygon& p = polygons[i];
    for (int k = 0; k < p.count; ++k) {
      const Vec2 u = p.v[static_cast<size_t>(k)];
      const Vec2 w = p.v[static_cast<size_t>((k + 1) % p.count)];
      const double len = distance(u, w);
      // Counter-clockwise polygon: the outward normal of edge u->w is (dy, -dx).
      const double nx = (w.y - u.y) / len, ny = -(w.x - u.x) / len;
      edges[i * ConvexPolygon::kMaxVertices + k] = {static_cast<float>(nx), static_cast<float>(ny),
                                                    static_cast<float>(nx * u.x + ny * u.y)};
      xmin = std::min(xmin, static_cast<float>(u.x));
      xmax = std::max(xmax, static_cast<float>(u.x));
      ymin = std::min(ymin, static_cast<float>(u.y));
      ymax = std::max(ymax, static_cast<float>(u.y));
    }
    edge_count[i] = p.count;
  }
  if (count == 0) return;
  const Box b = pixel_box(xmin, xmax, ymin, ymax);
  for (int row = b.r0; row <= b.r1; ++row) {
    const float y = px_y(row);
    for (int col = b.c0; col <= b.c1; ++col) {
      const float x = px_x(col);
      float sd = INFINITY;
      for (int i = 0; i < count; ++i) {
        float piece = -INFINITY;
        for (int k = 0; k < edge_count[i]; ++k) {
          const Edge& e = edges[i * ConvexPolygon::kMaxVertices + k];
          piece = std::max(piece, e.nx * x + e.ny * y - e.d);
        }
        sd = std::min(sd, piece);
      }
      blend(pixel(frame, row, col), colour, coverage(sd));
    }
  }
}

void draw_arm(Frame* frame, const JointAngles& q) {
  const ArmFrames f = ur10_forward(q);
  auto at = [&](size_t i) { return table_xy(f.origin[i]); };
  // Lowest links first (painter's order by height): the wrist links at flange level, then
  // the forearm and the upper arm, which rise to the elbow.
  fill_capsule(frame, at(4), at(5), ArmLinkRadii::kWrist, colours::kArm);
  fill_capsule(frame, at(3), at(4), ArmLinkRadii::kWrist, colours::kArm);
  fill_capsule(frame, at(2), at(3), ArmLinkRadii::kForearm, colours::kArm);
  fill_capsule(frame, at(1), at(2), ArmLinkRadii::kUpperArm, colours::kArm);
}

void Rasterizer::set_static_scene(const ObstacleShape& obstacle, Vec2 goal) {
  fill_frame(&background_, colours::kFloor);
  ConvexPolygon table;
  table.v = {Vec2{-kTableHalfX, -kTableHalfY}, Vec2{kTableHalfX, -kTableHalfY},
             Vec2{kTableHalfX, kTableHalfY}, Vec2{-kTableHalfX, kTableHalfY}};
  table.count = 4;
  fill_polygons(&background_, &table, 1, colours::kTable);
  fill_disc(&background_, goal, kGoalMarkerRadius, colours::kGoal);
  fill_polygons(&background_, obstacle.piece.data(), obstacle.count, colours::kObstacle);
}

void Rasterizer::render(const DynamicScene& scene, Frame* out) const {
  *out = background_;
  for (int i = 0; i < kNumDistractors; ++i) {
    fill_disc(out, scene.distractors[static_cast<size_t>(i)], kDistractorRadius,
              scene.distractor_colours[static_cast<size_t>(i)]);
  }
  draw_arm(out, scene.joints);
  fill_disc(out, scene.tip, kTipRadius, colours::kTip);
}

}  // namespace sim
}  // namespace sf

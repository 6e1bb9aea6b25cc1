// Triangles in a plane (UV space, a chart's plane, texel space), shared by the atlas and the
// rasteriser: areas, bounds, overlap, and the triangles of a patch.
#pragma once

#include <array>
#include <limits>

#include "solver/scene/scene.h"

namespace penumbra::lightmaps {

// Triangles overlap when their interiors share more than this (in UV, or relative chart units):
// faces that merely touch along an edge or at a corner do not.
constexpr double kOverlapTolerance = 1e-9;

using Triangle2 = std::array<Vec2, 3>;

inline double cross2(const Vec2& a, const Vec2& b) { return a.x * b.y - a.y * b.x; }

inline double signed_area(const Triangle2& t) { return 0.5 * cross2(t[1] - t[0], t[2] - t[0]); }

// A patch is one triangle (0,1,2) or a quad split along its 0-2 diagonal: (0,1,2) and (0,2,3).
inline int triangle_count(const Patch& patch) { return patch.corner_count == 4 ? 2 : 1; }

inline std::array<int, 3> triangle_corners(int half) {
  return half == 0 ? std::array<int, 3>{0, 1, 2} : std::array<int, 3>{0, 2, 3};
}

// True when the interiors of the two triangles share more than `tolerance` across every axis.
bool triangles_overlap(const Triangle2& a, const Triangle2& b, double tolerance);

struct Box2 {
  Vec2 min{std::numeric_limits<double>::infinity()};
  Vec2 max{-std::numeric_limits<double>::infinity()};
  void add(const Vec2& p) {
    min = glm::min(min, p);
    max = glm::max(max, p);
  }
};

inline Box2 bounds_of(const Triangle2& t) {
  Box2 box;
  for (const Vec2& p : t) box.add(p);
  return box;
}

}  // namespace penumbra::lightmaps

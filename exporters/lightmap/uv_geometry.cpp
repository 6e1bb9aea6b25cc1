// The separating-axis overlap test of two planar triangles.
#include "exporters/lightmap/uv_geometry.h"

#include <algorithm>

namespace penumbra::lightmaps {
namespace {

// Separating-axis test over the edge normals of `a`: true when some axis separates the two
// triangles or lets them only touch.
bool separated_by_edges_of(const Triangle2& a, const Triangle2& b, double tolerance) {
  for (int i = 0; i < 3; ++i) {
    const Vec2 edge = a[(i + 1) % 3] - a[i];
    const double length = glm::length(edge);
    if (!(length > 0)) continue;
    const Vec2 axis(-edge.y / length, edge.x / length);
    double a_min = std::numeric_limits<double>::infinity(), a_max = -a_min;
    double b_min = a_min, b_max = -a_min;
    for (int k = 0; k < 3; ++k) {
      const double pa = glm::dot(axis, a[k]), pb = glm::dot(axis, b[k]);
      a_min = std::min(a_min, pa);
      a_max = std::max(a_max, pa);
      b_min = std::min(b_min, pb);
      b_max = std::max(b_max, pb);
    }
    if (a_max - b_min <= tolerance || b_max - a_min <= tolerance) return true;
  }
  return false;
}

}  // namespace

bool triangles_overlap(const Triangle2& a, const Triangle2& b, double tolerance) {
  return !separated_by_edges_of(a, b, tolerance) && !separated_by_edges_of(b, a, tolerance);
}

}  // namespace penumbra::lightmaps

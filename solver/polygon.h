// Small geometry of planar polygons shared by the loader, the form factors and the references.
#pragma once

#include <vector>

#include "solver/scene.h"

namespace penumbra {

// Twice the vector area of a polygon (Newell's vector: its direction is the normal of a planar
// polygon of any convexity), taken about the mean corner for precision far from the origin.
inline Vec3 doubled_vector_area(const std::vector<Vec3>& polygon) {
  Vec3 centre(0.0);
  for (const Vec3& p : polygon) centre += p;
  centre /= static_cast<double>(polygon.size());
  Vec3 sum(0.0);
  for (std::size_t i = 0; i < polygon.size(); ++i)
    sum += glm::cross(polygon[i] - centre, polygon[(i + 1) % polygon.size()] - centre);
  return sum;
}

inline double polygon_area(const std::vector<Vec3>& polygon) { return 0.5 * glm::length(doubled_vector_area(polygon)); }

}  // namespace penumbra

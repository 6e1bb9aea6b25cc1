// Small geometry of planar polygons and segments, shared by every stage: one definition each.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>
#include <vector>

#include "solver/math/vec.h"

namespace penumbra {

// Twice the vector area of a polygon (Newell's vector: its direction is the normal of a planar
// polygon of any convexity), taken about the mean corner for precision far from the origin.
inline Vec3 doubled_vector_area(const Vec3* polygon, std::size_t count) {
  Vec3 centre(0.0);
  for (std::size_t i = 0; i < count; ++i) centre += polygon[i];
  centre /= static_cast<double>(count);
  Vec3 sum(0.0);
  for (std::size_t i = 0; i < count; ++i) sum += glm::cross(polygon[i] - centre, polygon[(i + 1) % count] - centre);
  return sum;
}
inline Vec3 doubled_vector_area(const std::vector<Vec3>& polygon) { return doubled_vector_area(polygon.data(), polygon.size()); }

inline double polygon_area(const std::vector<Vec3>& polygon) { return 0.5 * glm::length(doubled_vector_area(polygon)); }

// Area of a triangle or convex quad, as a fan about its first corner (element areas: the tree's ties
// between equal elements depend on these exact bits).
inline double polygon_area(const std::array<Vec3, 4>& corners, int corner_count) {
  Vec3 twice_area(0.0);
  for (int i = 1; i + 1 < corner_count; ++i) twice_area += glm::cross(corners[i] - corners[0], corners[i + 1] - corners[0]);
  return 0.5 * glm::length(twice_area);
}

// Mean of a triangle's or quad's corners (its centroid for triangles and parallelograms).
inline Vec3 corner_mean(const std::array<Vec3, 4>& corners, int corner_count) {
  Vec3 c(0.0);
  for (int i = 0; i < corner_count; ++i) c += corners[i] / double(corner_count);
  return c;
}

// Radius of the smallest sphere about `centre` that holds every corner.
inline double bounding_radius(const std::array<Vec3, 4>& corners, int corner_count, const Vec3& centre) {
  double radius = 0;
  for (int i = 0; i < corner_count; ++i) radius = std::max(radius, glm::length(corners[i] - centre));
  return radius;
}

// Distance between segments p0-p1 and q0-q1.
inline double segment_distance(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
  // Closest points of two segments, clamped (Ericson, Real-Time Collision Detection 5.1.9).
  const Vec3 d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = glm::dot(d1, d1), e = glm::dot(d2, d2), f = glm::dot(d2, r);
  double s = 0, t = 0;
  if (a <= 0 && e <= 0) return glm::length(r);
  if (a <= 0) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = glm::dot(d1, r);
    if (e <= 0) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = glm::dot(d1, d2), denom = a * e - b * b;
      s = denom > 0 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return glm::length((p0 + s * d1) - (q0 + t * d2));
}

// Uniform points of a convex polygon: a triangle of its fan chosen by area, then a point within it.
class ConvexPolygonSampler {
 public:
  explicit ConvexPolygonSampler(std::vector<Vec3> polygon) : polygon_(std::move(polygon)) {
    double total = 0;
    for (std::size_t i = 1; i + 1 < polygon_.size(); ++i)
      cumulative_.push_back(total += 0.5 * glm::length(glm::cross(polygon_[i] - polygon_[0], polygon_[i + 1] - polygon_[0])));
    for (double& c : cumulative_) c /= total;
  }
  bool empty() const { return cumulative_.empty() || !(cumulative_.back() > 0); }
  Vec3 at(double u, double v) const {
    std::size_t k = 0;
    while (k + 1 < cumulative_.size() && u >= cumulative_[k]) ++k;
    const double low = k > 0 ? cumulative_[k - 1] : 0.0;
    const double w = std::clamp((u - low) / std::max(cumulative_[k] - low, 1e-300), 0.0, 1.0);
    const double root = std::sqrt(w);
    return (1 - root) * polygon_[0] + root * (1 - v) * polygon_[k + 1] + root * v * polygon_[k + 2];
  }

 private:
  std::vector<Vec3> polygon_;
  std::vector<double> cumulative_;
};

}  // namespace penumbra

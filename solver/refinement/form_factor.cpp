#include "solver/refinement/form_factor.h"

#include "solver/math/geometry.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace penumbra {

namespace {

constexpr double kPi = 3.14159265358979323846;

struct PolygonView {
  const Vec3* points;
  std::size_t count;
};

// A triangle or quad clipped by one plane has at most five corners: no allocation on the hot paths.
struct SmallPolygon {
  std::array<Vec3, 8> points{};
  std::size_t count = 0;
  void push_back(const Vec3& p) { points[count++] = p; }
  std::size_t size() const { return count; }
  const Vec3& operator[](std::size_t i) const { return points[i]; }
};

double polygon_extent(PolygonView polygon) {
  Vec3 lo = polygon.points[0], hi = polygon.points[0];
  for (std::size_t i = 0; i < polygon.count; ++i) {
    lo = glm::min(lo, polygon.points[i]);
    hi = glm::max(hi, polygon.points[i]);
  }
  return glm::length(hi - lo);
}

template <class Buffer>
void clip_into(PolygonView polygon, const Vec3& origin, const Vec3& normal, Buffer& clipped) {
  for (std::size_t i = 0; i < polygon.count; ++i) {
    const Vec3& current = polygon.points[i];
    const Vec3& next = polygon.points[(i + 1) % polygon.count];
    const double d_current = glm::dot(current - origin, normal);
    const double d_next = glm::dot(next - origin, normal);
    if (d_current >= 0) clipped.push_back(current);
    // Only a strict sign change makes a new vertex: a vertex on the plane is kept as it is, once.
    if ((d_current > 0 && d_next < 0) || (d_current < 0 && d_next > 0)) {
      const double t = d_current / (d_current - d_next);
      clipped.push_back(current + t * (next - current));
    }
  }
}

template <class Buffer>
double contour_form_factor(const Vec3& x, const Vec3& n, PolygonView polygon, Buffer& visible) {
  if (polygon.count < 3) return 0.0;
  const Vec3 area_vector = doubled_vector_area(polygon.points, polygon.count);
  const double area_vector_length = glm::length(area_vector);
  if (area_vector_length == 0) return 0.0;
  // A point in the polygon's plane sees it edge-on (this includes points on its edges); the
  // tolerance is a few roundings of the height, above which the contour formula stays accurate.
  const double extent = polygon_extent(polygon);
  const double height = glm::dot(x - polygon.points[0], area_vector / area_vector_length);
  if (std::abs(height) <= 1e-14 * extent) return 0.0;

  clip_into(polygon, x, n, visible);
  if (visible.size() < 3) return 0.0;
  double sum = 0.0;
  for (std::size_t i = 0; i < visible.size(); ++i) {
    const Vec3 r_i = visible[i] - x;
    const Vec3 r_next = visible[(i + 1) % visible.size()] - x;
    const Vec3 normal_of_edge_plane = glm::cross(r_i, r_next);
    const double sine_term = glm::length(normal_of_edge_plane);
    // x on the edge's line outside the edge (angle 0) adds nothing; x off the polygon's plane
    // cannot lie on the edge itself.
    if (sine_term == 0) continue;
    const double angle = std::atan2(sine_term, glm::dot(r_i, r_next));
    sum += angle * glm::dot(n, normal_of_edge_plane) / sine_term;
  }
  return std::clamp(std::abs(sum) / (2.0 * kPi), 0.0, 1.0);
}

}  // namespace

std::vector<Vec3> clip_polygon_to_half_space(const std::vector<Vec3>& polygon, const Vec3& origin,
                                             const Vec3& normal) {
  std::vector<Vec3> clipped;
  clipped.reserve(polygon.size() + 2);
  clip_into({polygon.data(), polygon.size()}, origin, normal, clipped);
  return clipped;
}

std::vector<Vec3> intersect_convex_polygons(const std::vector<Vec3>& a, const std::vector<Vec3>& b,
                                            const Vec3& plane_normal) {
  if (a.size() < 3 || b.size() < 3) return {};
  // Inward edge normals of b need its winding about plane_normal.
  const double winding = glm::dot(doubled_vector_area(b), plane_normal) >= 0 ? 1.0 : -1.0;
  std::vector<Vec3> result = a;
  for (std::size_t j = 0; j < b.size() && result.size() >= 3; ++j) {
    const Vec3 edge = b[(j + 1) % b.size()] - b[j];
    const Vec3 inward = winding * glm::cross(plane_normal, edge);
    if (glm::dot(inward, inward) == 0) continue;  // a repeated vertex of b bounds nothing
    result = clip_polygon_to_half_space(result, b[j], inward);
  }
  if (result.size() < 3) return {};
  return result;
}

double point_to_polygon_form_factor(const Vec3& x, const Vec3& n, const std::vector<Vec3>& polygon) {
  std::vector<Vec3> visible;
  visible.reserve(polygon.size() + 2);
  return contour_form_factor(x, n, {polygon.data(), polygon.size()}, visible);
}

double point_to_polygon_form_factor(const Vec3& x, const Vec3& n, const std::array<Vec3, 4>& corners, int corner_count) {
  SmallPolygon visible;
  return contour_form_factor(x, n, {corners.data(), static_cast<std::size_t>(corner_count)}, visible);
}

double quadrature_form_factor(const Vec3& x, const Vec3& n, const std::array<Vec3, 4>& corners, int corner_count,
                              const Vec3& element_normal, QuadratureOrder order) {
  const auto kernel = [&](const Vec3& y) { return form_factor_kernel(x, n, y, element_normal); };
  const bool low = order == QuadratureOrder::far;
  double sum = 0;
  if (corner_count == 4) {
    // Gauss-Legendre nodes and weights on [0, 1]: three points (1/2 -+ sqrt(3/20), 1/2), or two (1/2 -+ sqrt(1/12)).
    static constexpr double node3[3] = {0.1127016653792583, 0.5, 0.8872983346207417};
    static constexpr double weight3[3] = {5.0 / 18, 8.0 / 18, 5.0 / 18};
    static constexpr double node2[2] = {0.21132486540518713, 0.7886751345948129};
    static constexpr double weight2[2] = {0.5, 0.5};
    const double* node = low ? node2 : node3;
    const double* weight = low ? weight2 : weight3;
    const int points = low ? 2 : 3;
    // The bilinear map p(u, v) = c0 + u a + v b + u v t, whose Jacobian along the planar element's
    // normal, n . (a + v t) x (b + u t), is linear in u and v (t x t = 0).
    const auto& c = corners;
    const Vec3 a = c[1] - c[0], b = c[3] - c[0], t = c[2] - c[3] - c[1] + c[0];
    const double j0 = glm::dot(glm::cross(a, b), element_normal);
    const double ju = glm::dot(glm::cross(a, t), element_normal), jv = glm::dot(glm::cross(t, b), element_normal);
    for (int i = 0; i < points; ++i) {
      const double u = node[i];
      for (int j = 0; j < points; ++j) {
        const double v = node[j];
        const Vec3 y = c[0] + u * a + v * b + (u * v) * t;
        sum += weight[i] * weight[j] * std::abs(j0 + u * ju + v * jv) * kernel(y);
      }
    }
  } else if (low) {
    // Three interior points (barycentric 2/3, 1/6, 1/6), degree 2.
    const auto& c = corners;
    const double area = 0.5 * glm::length(glm::cross(c[1] - c[0], c[2] - c[0]));
    constexpr double a = 1.0 / 6, b = 2.0 / 3;
    sum = area / 3 * (kernel(b * c[0] + a * c[1] + a * c[2]) + kernel(a * c[0] + b * c[1] + a * c[2]) + kernel(a * c[0] + a * c[1] + b * c[2]));
  } else {
    // Radon's rule: the centroid, and two orbits of three points (barycentric a, a, b).
    // a = (6 -+ sqrt 15) / 21, b = 1 - 2a, w = (155 -+ sqrt 15) / 1200.
    static constexpr double a1 = 0.10128650732345633, b1 = 0.7974269853530872, w1 = 0.12593918054482717;
    static constexpr double a2 = 0.47014206410511505, b2 = 0.05971587178976981, w2 = 0.13239415278850616;
    const auto& c = corners;
    const auto orbit = [&](double a, double b) {
      return kernel(b * c[0] + a * c[1] + a * c[2]) + kernel(a * c[0] + b * c[1] + a * c[2]) +
             kernel(a * c[0] + a * c[1] + b * c[2]);
    };
    const double area = 0.5 * glm::length(glm::cross(c[1] - c[0], c[2] - c[0]));
    sum = area * (0.225 * kernel((c[0] + c[1] + c[2]) / 3.0) + w1 * orbit(a1, b1) + w2 * orbit(a2, b2));
  }
  return std::clamp(sum, 0.0, 1.0);
}

double parallel_rectangles_form_factor(double a, double b, double c) {
  const double X = a / c;
  const double Y = b / c;
  const double X2 = X * X;
  const double Y2 = Y * Y;
  const double sqrt_1_Y2 = std::sqrt(1 + Y2);
  const double sqrt_1_X2 = std::sqrt(1 + X2);
  const double bracket = 0.5 * std::log((1 + X2) * (1 + Y2) / (1 + X2 + Y2)) +
                         X * sqrt_1_Y2 * std::atan(X / sqrt_1_Y2) +
                         Y * sqrt_1_X2 * std::atan(Y / sqrt_1_X2) - X * std::atan(X) -
                         Y * std::atan(Y);
  return 2.0 / (kPi * X * Y) * bracket;
}

}  // namespace penumbra

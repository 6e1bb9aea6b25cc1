// Analytic form factors (no visibility): the ground truth the sampled estimates are checked against,
// and the bounded estimate used where the kernel is singular (elements that touch).
#pragma once

#include <array>
#include <cmath>
#include <vector>

#include "solver/scene/scene.h"

namespace penumbra {

// The form factor's kernel k(x, y) = cos(theta_x) cos(theta_y) / (pi r^2) between two points with unit
// normals, without visibility; 0 behind either surface.
inline double form_factor_kernel(const Vec3& x, const Vec3& nx, const Vec3& y, const Vec3& ny) {
  const Vec3 d = y - x;
  const double r2 = glm::dot(d, d);
  if (r2 <= 0) return 0;
  const double cos_x = glm::dot(nx, d), cos_y = -glm::dot(ny, d);
  if (cos_x <= 0 || cos_y <= 0) return 0;
  return cos_x * cos_y / (M_PI * r2 * r2);
}

// Differential-area-to-polygon form factor by Lambert's contour formula, from point x with unit
// normal n to the polygon (any winding, convex or not, planar). The polygon is first clipped to the
// half-space in front of x's tangent plane; a point in the polygon's plane gives 0. Result in [0, 1].
double point_to_polygon_form_factor(const Vec3& x, const Vec3& n, const std::vector<Vec3>& polygon);
// The same for a triangle or convex quad (an element's corners), without allocating.
double point_to_polygon_form_factor(const Vec3& x, const Vec3& n, const std::array<Vec3, 4>& corners, int corner_count);

// The same for a triangle or convex quad lying wholly in front of x's tangent plane, with the element's
// unit normal facing x, by quadrature of form_factor_kernel: a 3 x 3 Gauss product rule on a
// quad's bilinear map, Radon's 7-point rule (degree 5) on a triangle. It does not clip: the caller
// checks the element is above the horizon. From 4 radii of the element's bounding sphere it is within
// 0.003% of Lambert's formula at any orientation, and has no arc tangents. QuadratureOrder::far takes
// a 2 x 2 product rule and a 3-point rule on triangles (degree 3 and 2): from 8 radii within 0.1%.
enum class QuadratureOrder { near, far };
double quadrature_form_factor(const Vec3& x, const Vec3& n, const std::array<Vec3, 4>& corners, int corner_count,
                              const Vec3& element_normal, QuadratureOrder order = QuadratureOrder::near);

// Clips a convex or concave polygon to the half-space {p : dot(p - origin, normal) >= 0}
// (Sutherland-Hodgman). May return fewer than 3 points.
std::vector<Vec3> clip_polygon_to_half_space(const std::vector<Vec3>& polygon, const Vec3& origin,
                                             const Vec3& normal);

// Intersection of two convex polygons lying in one plane with the given normal. May be empty.
std::vector<Vec3> intersect_convex_polygons(const std::vector<Vec3>& a, const std::vector<Vec3>& b,
                                            const Vec3& plane_normal);

// Closed form of two parallel, directly opposed a x b rectangles at distance c (reference-data.md).
double parallel_rectangles_form_factor(double a, double b, double c);

}  // namespace penumbra

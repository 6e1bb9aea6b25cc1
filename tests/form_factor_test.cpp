// Analytic form factors against reference-data.md, the closed form, quadrature and Monte Carlo.
#include "solver/refinement/form_factor.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace penumbra {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::vector<Vec3> coaxial_unit_square(double height) {
  return {{-0.5, -0.5, height}, {0.5, -0.5, height}, {0.5, 0.5, height}, {-0.5, 0.5, height}};
}

// The wall x = 0 standing on the floor z = 0 along their shared edge, the y axis from 0 to 1.
std::vector<Vec3> unit_wall() { return {{0, 0, 0}, {0, 1, 0}, {0, 1, 1}, {0, 0, 1}}; }

double area_of(const std::vector<Vec3>& polygon) {
  Vec3 sum(0.0);
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    sum += glm::cross(polygon[i], polygon[(i + 1) % polygon.size()]);
  }
  return 0.5 * glm::length(sum);
}

// Nodes and weights of n-point Gauss-Legendre quadrature on [0, 1] (Newton on P_n).
void gauss_legendre(int n, std::vector<double>& nodes, std::vector<double>& weights) {
  nodes.assign(n, 0.0);
  weights.assign(n, 0.0);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(kPi * (i + 0.75) / (n + 0.5));
    double derivative = 0;
    for (int iteration = 0; iteration < 100; ++iteration) {
      double p0 = 1, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      derivative = n * (z * p1 - p0) / (z * z - 1);
      const double step = p1 / derivative;
      z -= step;
      if (std::abs(step) < 1e-16) break;
    }
    nodes[i] = 0.5 * (1 + z);
    weights[i] = 1.0 / ((1 - z * z) * derivative * derivative);  // (2/((1-z^2)P'^2)) / 2 for [0,1]
  }
}

// Patch-to-patch form factor of the floor rectangle [0,a]x[0,b] (z = 0, normal +z) to the polygon,
// as the floor's mean of the point form factor.
double floor_to_polygon_form_factor(const std::vector<Vec3>& polygon, double a = 1, double b = 1) {
  std::vector<double> nodes, weights;
  gauss_legendre(32, nodes, weights);
  double sum = 0;
  for (int i = 0; i < 32; ++i) {
    for (int j = 0; j < 32; ++j) {
      sum += weights[i] * weights[j] *
             point_to_polygon_form_factor({a * nodes[i], b * nodes[j], 0}, {0, 0, 1}, polygon);
    }
  }
  return sum;
}

TEST(PointToPolygonFormFactor, CoaxialUnitSquareMatchesReferenceTable) {
  const Vec3 x(0.0), up(0, 0, 1);
  EXPECT_NEAR(point_to_polygon_form_factor(x, up, coaxial_unit_square(0.5)), 0.5541264240, 1e-10);
  EXPECT_NEAR(point_to_polygon_form_factor(x, up, coaxial_unit_square(1.0)), 0.2394564705, 1e-10);
  EXPECT_NEAR(point_to_polygon_form_factor(x, up, coaxial_unit_square(2.0)), 0.0734776348, 1e-10);
}

TEST(PointToPolygonFormFactor, WindingDoesNotMatter) {
  std::vector<Vec3> square = coaxial_unit_square(1.0);
  const std::vector<Vec3> reversed(square.rbegin(), square.rend());
  EXPECT_NEAR(point_to_polygon_form_factor(Vec3(0.0), {0, 0, 1}, reversed), 0.2394564705, 1e-10);
}

TEST(PointToPolygonFormFactor, FloorPointToAdjacentWallMatchesReferenceTable) {
  const Vec3 up(0, 0, 1);
  EXPECT_NEAR(point_to_polygon_form_factor({0.5, 0.5, 0}, up, unit_wall()), 0.190136, 1e-6);
  EXPECT_NEAR(point_to_polygon_form_factor({0.1, 0.5, 0}, up, unit_wall()), 0.422545, 1e-6);
  EXPECT_NEAR(point_to_polygon_form_factor({0.01, 0.5, 0}, up, unit_wall()), 0.492159, 1e-6);
  EXPECT_NEAR(point_to_polygon_form_factor({1e-4, 0.5, 0}, up, unit_wall()), 0.499922, 1e-6);
}

TEST(PointToPolygonFormFactor, ApproachingTheSharedEdgeStaysFiniteAndBounded) {
  for (double distance : {1e-6, 1e-9, 1e-12}) {
    const double f = point_to_polygon_form_factor({distance, 0.5, 0}, {0, 0, 1}, unit_wall());
    EXPECT_TRUE(std::isfinite(f));
    EXPECT_GE(f, 0.0);
    EXPECT_LE(f, 0.5);
    EXPECT_NEAR(f, 0.5, 1e-5) << "distance " << distance;
  }
}

TEST(PointToPolygonFormFactor, PointOnTheSharedEdgeGivesZero) {
  EXPECT_EQ(point_to_polygon_form_factor({0, 0.5, 0}, {0, 0, 1}, unit_wall()), 0.0);
  EXPECT_EQ(point_to_polygon_form_factor({0, 0, 0}, {0, 0, 1}, unit_wall()), 0.0);
}

TEST(PointToPolygonFormFactor, PointInsideThePolygonsPlaneGivesZero) {
  EXPECT_EQ(point_to_polygon_form_factor({0, 0, 1}, {0, 0, 1}, coaxial_unit_square(1.0)), 0.0);
  EXPECT_EQ(point_to_polygon_form_factor({3, 0, 1}, {0, 0, -1}, coaxial_unit_square(1.0)), 0.0);
}

TEST(PointToPolygonFormFactor, PolygonBehindThePointGivesZero) {
  EXPECT_EQ(point_to_polygon_form_factor(Vec3(0.0), {0, 0, 1}, coaxial_unit_square(-1.0)), 0.0);
  EXPECT_EQ(point_to_polygon_form_factor(Vec3(0.0), {0, 0, -1}, coaxial_unit_square(1.0)), 0.0);
}

// Fraction of cosine-distributed directions from x (normal +z) that hit a convex polygon: the
// point-to-polygon form factor by its definition, independent of the contour formula and clipping.
double monte_carlo_form_factor(const Vec3& x, const std::vector<Vec3>& polygon, int samples) {
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const Vec3 plane_normal = glm::normalize(glm::cross(polygon[1] - polygon[0], polygon[2] - polygon[0]));
  int hits = 0;
  for (int s = 0; s < samples; ++s) {
    const double u = uniform(rng), phi = 2 * kPi * uniform(rng);
    const Vec3 direction(std::sqrt(u) * std::cos(phi), std::sqrt(u) * std::sin(phi), std::sqrt(1 - u));
    const double denominator = glm::dot(direction, plane_normal);
    if (denominator == 0) continue;
    const double t = glm::dot(polygon[0] - x, plane_normal) / denominator;
    if (t <= 0) continue;
    const Vec3 hit = x + t * direction;
    bool inside = true;
    for (std::size_t i = 0; i < polygon.size() && inside; ++i) {
      const Vec3 edge = polygon[(i + 1) % polygon.size()] - polygon[i];
      inside = glm::dot(glm::cross(edge, hit - polygon[i]), plane_normal) >= 0;
    }
    hits += inside;
  }
  return static_cast<double>(hits) / samples;
}

TEST(PointToPolygonFormFactor, PolygonCrossingTheTangentPlaneMatchesMonteCarlo) {
  // A tilted quad from z = -0.5 to z = 1: only its upper part is in front of the point.
  const std::vector<Vec3> tilted = {{-0.5, 0.5, -0.5}, {0.5, 0.5, -0.5}, {0.5, 1.0, 1.0}, {-0.5, 1.0, 1.0}};
  const double analytic = point_to_polygon_form_factor(Vec3(0.0), {0, 0, 1}, tilted);
  const double sampled = monte_carlo_form_factor(Vec3(0.0), tilted, 1000000);
  EXPECT_GT(sampled, 0.05);
  EXPECT_NEAR(analytic, sampled, 0.01 * sampled);
}

TEST(PointToPolygonFormFactor, UnitSquaresFromGaussLegendreMatchReferenceTable) {
  // M1: parallel squares one unit apart; M2: the wall x = 0 sharing the floor's edge.
  const std::vector<Vec3> opposite = {{0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  EXPECT_NEAR(floor_to_polygon_form_factor(opposite), 0.199824895698, 1e-4 * 0.199824895698);
  EXPECT_NEAR(floor_to_polygon_form_factor(unit_wall()), 0.200043776075, 1e-4 * 0.200043776075);
}

// The closed form for a point under a corner of an a x b rectangle at height h, parallel to it.
double corner_point_form_factor(double a, double b, double h) {
  const double A = a / h, B = b / h, sa = std::sqrt(1 + A * A), sb = std::sqrt(1 + B * B);
  return (A / sa * std::atan(B / sa) + B / sb * std::atan(A / sb)) / (2 * kPi);
}

std::array<Vec3, 4> corners_of(const std::vector<Vec3>& polygon) {
  std::array<Vec3, 4> corners{};
  for (std::size_t i = 0; i < polygon.size(); ++i) corners[i] = polygon[i];
  return corners;
}

TEST(QuadratureFormFactor, CoaxialSquareMatchesTheClosedForm) {
  // Four corner rectangles make the square; 3 and 5 units up are 4.2 and 7.1 of its radius.
  for (double height : {3.0, 5.0}) {
    const double exact = 4 * corner_point_form_factor(0.5, 0.5, height);
    const double quadrature = quadrature_form_factor(Vec3(0.0), {0, 0, 1}, corners_of(coaxial_unit_square(height)), 4, {0, 0, -1});
    EXPECT_NEAR(quadrature / exact, 1.0, 3e-5) << "height " << height;
  }
  EXPECT_NEAR(4 * corner_point_form_factor(0.5, 0.5, 1.0), 0.2394564705, 1e-10);  // reference-data.md
}

// A trapezoid (its bilinear map's Jacobian varies) and a scalene triangle, seen from random points at
// `nearest` to nearest + 6 bounding radii, in front of them, with random normals that keep them above
// the horizon: the quadrature's ratio to Lambert's formula stays within `tolerance` of 1.
void expect_quadrature_agrees_with_lambert(double nearest, QuadratureOrder order, double tolerance) {
  const std::vector<std::vector<Vec3>> shapes = {{{-0.5, -0.4, 0}, {0.7, -0.4, 0}, {0.3, 0.5, 0}, {-0.4, 0.5, 0}},
                                                 {{-0.5, -0.3, 0}, {0.6, -0.4, 0}, {0.1, 0.7, 0}}};
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (const auto& shape : shapes) {
    Vec3 centre(0.0);
    for (const Vec3& c : shape) centre += c / double(shape.size());
    double radius = 0;
    for (const Vec3& c : shape) radius = std::max(radius, glm::length(c - centre));
    int checked = 0;
    while (checked < 400) {
      const Vec3 direction = glm::normalize(Vec3(normal(rng), normal(rng), normal(rng)));
      const Vec3 n = glm::normalize(Vec3(normal(rng), normal(rng), normal(rng)));
      const Vec3 x = centre + (nearest + 6 * uniform(rng)) * radius * direction;
      if (direction.z < 0.05 || glm::dot(n, centre - x) <= radius) continue;
      const double lambert = point_to_polygon_form_factor(x, n, shape);
      const double quadrature = quadrature_form_factor(x, n, corners_of(shape), static_cast<int>(shape.size()), {0, 0, 1}, order);
      ASSERT_NEAR(quadrature / lambert, 1.0, tolerance) << shape.size() << " corners, x " << x.x << " " << x.y << " " << x.z;
      ++checked;
    }
  }
}

TEST(QuadratureFormFactor, AgreesWithLambertFromFourRadiiAtAnyOrientation) {
  expect_quadrature_agrees_with_lambert(4, QuadratureOrder::near, 3e-5);
}

TEST(QuadratureFormFactor, FarRuleAgreesWithLambertFromEightRadii) {
  expect_quadrature_agrees_with_lambert(8, QuadratureOrder::far, 1e-3);
}

TEST(ParallelRectanglesFormFactor, UnitSquaresMatchReferenceTable) {
  EXPECT_NEAR(parallel_rectangles_form_factor(1, 1, 1), 0.199824895698, 1e-12);
}

TEST(ParallelRectanglesFormFactor, CubeClosureSumsToOne) {
  // Four walls (M2 each) and the opposite face (M1) enclose the floor: F sums to 1.
  const double wall = floor_to_polygon_form_factor(unit_wall());
  EXPECT_NEAR(4 * wall + parallel_rectangles_form_factor(1, 1, 1), 1.0, 1e-4);
}

TEST(ParallelRectanglesFormFactor, AgreesWithQuadratureForNonSquareRectangles) {
  // A 2 x 0.5 floor facing its copy at distances 0.5 and 3: the closed form against the mean of
  // the point formula.
  for (double c : {0.5, 3.0}) {
    const std::vector<Vec3> opposite = {{0, 0, c}, {2, 0, c}, {2, 0.5, c}, {0, 0.5, c}};
    EXPECT_NEAR(parallel_rectangles_form_factor(2, 0.5, c), floor_to_polygon_form_factor(opposite, 2, 0.5),
                1e-7)
        << "distance " << c;
  }
}

TEST(ClipPolygonToHalfSpace, KeepsTheFrontPart) {
  const std::vector<Vec3> square = {{0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 0}};
  const std::vector<Vec3> clipped = clip_polygon_to_half_space(square, {0.5, 0, 0}, {1, 0, 0});
  ASSERT_EQ(clipped.size(), 4u);
  EXPECT_NEAR(area_of(clipped), 3.0, 1e-12);
  EXPECT_TRUE(clip_polygon_to_half_space(square, {3, 0, 0}, {1, 0, 0}).size() < 3);
  EXPECT_EQ(clip_polygon_to_half_space(square, {-1, 0, 0}, {1, 0, 0}).size(), 4u);
}

TEST(ClipPolygonToHalfSpace, VertexOnThePlaneIsKeptOnce) {
  const std::vector<Vec3> triangle = {{0, 0, 0}, {1, -1, 0}, {1, 1, 0}};
  const std::vector<Vec3> clipped = clip_polygon_to_half_space(triangle, {0, 0, 0}, {1, 0, 0});
  EXPECT_EQ(clipped.size(), 3u);
  EXPECT_NEAR(area_of(clipped), 1.0, 1e-15);
}

TEST(IntersectConvexPolygons, OverlapOfTwoSquaresInEitherWinding) {
  const std::vector<Vec3> a = {{0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 0}};
  const std::vector<Vec3> b = {{1, 1, 0}, {3, 1, 0}, {3, 3, 0}, {1, 3, 0}};
  const std::vector<Vec3> b_reversed(b.rbegin(), b.rend());
  EXPECT_NEAR(area_of(intersect_convex_polygons(a, b, {0, 0, 1})), 1.0, 1e-12);
  EXPECT_NEAR(area_of(intersect_convex_polygons(a, b_reversed, {0, 0, 1})), 1.0, 1e-12);
  EXPECT_NEAR(area_of(intersect_convex_polygons(a, b, {0, 0, -1})), 1.0, 1e-12);
}

TEST(IntersectConvexPolygons, TriangleInsideSquareAndDisjointPolygons) {
  const std::vector<Vec3> square = {{0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 0}};
  const std::vector<Vec3> triangle = {{0.5, 0.5, 0}, {1.5, 0.5, 0}, {0.5, 1.5, 0}};
  EXPECT_NEAR(area_of(intersect_convex_polygons(square, triangle, {0, 0, 1})), 0.5, 1e-12);
  EXPECT_NEAR(area_of(intersect_convex_polygons(triangle, square, {0, 0, 1})), 0.5, 1e-12);
  const std::vector<Vec3> far = {{5, 5, 0}, {6, 5, 0}, {6, 6, 0}};
  EXPECT_TRUE(intersect_convex_polygons(square, far, {0, 0, 1}).empty());
}

}  // namespace
}  // namespace penumbra

// The conforming mesh: crack-free around hanging vertices, area-preserving, exact for constant
// fields, area-weighted at vertices, continuous across edges, welded only where the scene says so.
#include "solver/reconstruction/reconstruction.h"

#include <cmath>
#include <functional>
#include <map>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "solver/errors.h"
#include "solver/scene/scene.h"
#include "solver/solution.h"

namespace penumbra {
namespace {

using Field = std::function<Rgb(const Vec3&)>;
using Outline = std::function<bool(const Vec3&, const Vec3&)>;

double polygon_area(const Leaf& leaf) {
  Vec3 twice_area{0.0};
  for (int i = 1; i + 1 < leaf.corner_count; ++i) {
    twice_area += glm::cross(leaf.corners[i] - leaf.corners[0], leaf.corners[i + 1] - leaf.corners[0]);
  }
  return 0.5 * glm::length(twice_area);
}

Vec3 leaf_centre(const Leaf& leaf) {
  Vec3 sum{0.0};
  for (int i = 0; i < leaf.corner_count; ++i) sum += leaf.corners[i];
  return sum / static_cast<double>(leaf.corner_count);
}

Leaf make_leaf(int patch, int corner_count, std::array<Vec3, 4> corners) {
  Leaf leaf;
  leaf.patch = patch;
  leaf.corner_count = corner_count;
  leaf.corners = corners;
  leaf.area = polygon_area(leaf);
  return leaf;
}

Leaf whole_patch(const Scene& scene, int patch) {
  const Patch& p = scene.patches[patch];
  return make_leaf(patch, p.corner_count, p.corners);
}

// Midpoint subdivision as the element tree does it: quads at edge midpoints and centre, triangles at
// edge midpoints, children counter-clockwise like the parent.
std::vector<Leaf> split(const Leaf& leaf) {
  const auto& c = leaf.corners;
  const auto mid = [](const Vec3& a, const Vec3& b) { return 0.5 * (a + b); };
  if (leaf.corner_count == 3) {
    const Vec3 m01 = mid(c[0], c[1]), m12 = mid(c[1], c[2]), m20 = mid(c[2], c[0]);
    return {make_leaf(leaf.patch, 3, {c[0], m01, m20}), make_leaf(leaf.patch, 3, {m01, c[1], m12}),
            make_leaf(leaf.patch, 3, {m20, m12, c[2]}), make_leaf(leaf.patch, 3, {m01, m12, m20})};
  }
  const Vec3 m01 = mid(c[0], c[1]), m12 = mid(c[1], c[2]), m23 = mid(c[2], c[3]), m30 = mid(c[3], c[0]);
  const Vec3 centre = mid(m01, m23);
  return {make_leaf(leaf.patch, 4, {c[0], m01, centre, m30}), make_leaf(leaf.patch, 4, {m01, c[1], m12, centre}),
          make_leaf(leaf.patch, 4, {centre, m12, c[2], m23}), make_leaf(leaf.patch, 4, {m30, centre, m23, c[3]})};
}

// Splits the leaf while `refine(leaf, depth)` says so.
void refine(const Leaf& leaf, int depth, const std::function<bool(const Leaf&, int)>& should_split,
            std::vector<Leaf>& out) {
  if (!should_split(leaf, depth)) {
    out.push_back(leaf);
    return;
  }
  for (const Leaf& child : split(leaf)) refine(child, depth + 1, should_split, out);
}

struct Leaves {
  std::vector<Leaf> leaves;
  std::vector<std::size_t> patch_begin{0};

  void add_patch(const std::vector<Leaf>& patch_leaves) {
    leaves.insert(leaves.end(), patch_leaves.begin(), patch_leaves.end());
    patch_begin.push_back(leaves.size());
  }
  void sample(const Field& field) {
    for (Leaf& leaf : leaves) leaf.radiosity = field(leaf_centre(leaf));
  }
  double area() const {
    double sum = 0;
    for (const Leaf& leaf : leaves) sum += leaf.area;
    return sum;
  }
};

Scene make_scene(const std::vector<std::vector<Vec3>>& polygons, const std::vector<std::vector<int>>& ids = {},
                 const std::vector<int>& materials = {}) {
  Scene scene;
  scene.add_material(Material{"grey", Rgb(0.5), Rgb(0.0), 1});
  scene.add_material(Material{"white", Rgb(0.8), Rgb(0.0), 2});
  scene.add_object("room");
  for (std::size_t i = 0; i < polygons.size(); ++i) {
    scene.add_polygon(polygons[i], materials.empty() ? 0 : materials[i], 0, static_cast<int>(i + 1),
                      ids.empty() ? std::vector<int>{} : ids[i]);
  }
  scene.update_bounds();
  return scene;
}

const std::vector<Vec3> kUnitSquare{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};

bool on_rectangle_outline(const Vec3& a, const Vec3& b, double x0, double x1, double y0, double y1) {
  const auto same = [](double u, double v) { return std::abs(u - v) < 1e-12; };
  return (same(a.x, x0) && same(b.x, x0)) || (same(a.x, x1) && same(b.x, x1)) ||
         (same(a.y, y0) && same(b.y, y0)) || (same(a.y, y1) && same(b.y, y1));
}

double triangle_area(const ConformingMesh& mesh, const std::array<int, 3>& t) {
  const Vec3& a = mesh.positions[t[0]];
  return 0.5 * glm::length(glm::cross(mesh.positions[t[1]] - a, mesh.positions[t[2]] - a));
}

int find_vertex(const ConformingMesh& mesh, const Vec3& position) {
  int found = -1;
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    if (glm::length(mesh.positions[v] - position) < 1e-12) {
      EXPECT_EQ(found, -1) << "two vertices at (" << position.x << ", " << position.y << ")";
      found = static_cast<int>(v);
    }
  }
  return found;
}

// Crack-free: every edge is shared by two triangles unless it lies on the outline of the surface;
// triangles have area, face the patch's front, cover the leaves exactly and are grouped by patch.
void expect_conforming(const Scene& scene, const ConformingMesh& mesh, const Leaves& leaves,
                       const Outline& on_outline) {
  ASSERT_EQ(mesh.triangles.size(), mesh.triangle_patch.size());
  ASSERT_EQ(mesh.positions.size(), mesh.radiosity.size());
  ASSERT_EQ(mesh.positions.size(), mesh.vertex_patch.size());
  ASSERT_EQ(mesh.patch_triangle_begin.size(), scene.patches.size() + 1);
  EXPECT_EQ(mesh.patch_triangle_begin.front(), 0u);
  EXPECT_EQ(mesh.patch_triangle_begin.back(), mesh.triangles.size());
  for (std::size_t p = 0; p < scene.patches.size(); ++p) {
    EXPECT_LT(mesh.patch_triangle_begin[p], mesh.patch_triangle_begin[p + 1]) << "patch " << p;
    for (std::size_t t = mesh.patch_triangle_begin[p]; t < mesh.patch_triangle_begin[p + 1]; ++t) {
      EXPECT_EQ(mesh.triangle_patch[t], static_cast<int>(p));
    }
  }
  std::map<std::pair<int, int>, int> edge_uses;
  double area = 0;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    const Vec3& a = mesh.positions[tri[0]];
    const Vec3 normal = glm::cross(mesh.positions[tri[1]] - a, mesh.positions[tri[2]] - a);
    EXPECT_GT(triangle_area(mesh, tri), 1e-9) << "triangle " << t;
    EXPECT_GT(glm::dot(normal, scene.patches[mesh.triangle_patch[t]].normal), 0) << "triangle " << t;
    area += triangle_area(mesh, tri);
    for (int k = 0; k < 3; ++k) {
      const int u = tri[k], v = tri[(k + 1) % 3];
      ++edge_uses[{std::min(u, v), std::max(u, v)}];
    }
  }
  EXPECT_NEAR(area, leaves.area(), 1e-12 * leaves.area());
  for (const auto& [edge, uses] : edge_uses) {
    const Vec3& a = mesh.positions[edge.first];
    const Vec3& b = mesh.positions[edge.second];
    EXPECT_LE(uses, 2) << "edge (" << a.x << ", " << a.y << ", " << a.z << ") - (" << b.x << ", " << b.y
                       << ", " << b.z << ")";
    if (uses == 1) {
      EXPECT_TRUE(on_outline(a, b)) << "crack at (" << a.x << ", " << a.y << ", " << a.z << ") - (" << b.x
                                    << ", " << b.y << ", " << b.z << ")";
    }
  }
}

// Points just either side of every edge shared by two triangles read the same radiosity.
void expect_continuous(const ConformingMesh& mesh) {
  std::map<std::pair<int, int>, std::vector<int>> edge_triangles;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const int u = mesh.triangles[t][k], v = mesh.triangles[t][(k + 1) % 3];
      edge_triangles[{std::min(u, v), std::max(u, v)}].push_back(static_cast<int>(t));
    }
  }
  for (const auto& [edge, triangles] : edge_triangles) {
    if (triangles.size() != 2 || mesh.triangle_patch[triangles[0]] != mesh.triangle_patch[triangles[1]]) continue;
    const int patch = mesh.triangle_patch[triangles[0]];
    const Vec3& a = mesh.positions[edge.first];
    const Vec3& b = mesh.positions[edge.second];
    const auto& tri = mesh.triangles[triangles[0]];
    const Vec3 normal = glm::normalize(
        glm::cross(mesh.positions[tri[1]] - mesh.positions[tri[0]], mesh.positions[tri[2]] - mesh.positions[tri[0]]));
    const Vec3 across = 1e-11 * glm::normalize(glm::cross(normal, b - a));
    for (double t : {0.13, 0.5, 0.91}) {
      const Vec3 on_edge = a + t * (b - a);
      const Rgb left = radiosity_at(mesh, patch, on_edge + across);
      const Rgb right = radiosity_at(mesh, patch, on_edge - across);
      EXPECT_NEAR(left.x, right.x, 1e-9);
      EXPECT_NEAR(left.y, right.y, 1e-9);
      EXPECT_NEAR(left.z, right.z, 1e-9);
    }
  }
}

void expect_rgb_near(const Rgb& actual, const Rgb& expected, double tolerance) {
  EXPECT_NEAR(actual.x, expected.x, tolerance);
  EXPECT_NEAR(actual.y, expected.y, tolerance);
  EXPECT_NEAR(actual.z, expected.z, tolerance);
}

Rgb linear_field(const Vec3& p) { return Rgb(p.x, 1 + 2 * p.x + 3 * p.y, 5 - p.y); }

// The unit square split into four, its lower-left quarter split again: the quarter's children put
// hanging vertices at (0.5, 0.25) and (0.25, 0.5) on the edges of two big neighbours.
Leaves one_hanging_level(const Scene& scene) {
  Leaves leaves;
  std::vector<Leaf> patch_leaves;
  refine(whole_patch(scene, 0), 0,
         [](const Leaf& leaf, int depth) {
           const Vec3 c = leaf_centre(leaf);
           return depth == 0 || (depth == 1 && c.x < 0.5 && c.y < 0.5);
         },
         patch_leaves);
  leaves.add_patch(patch_leaves);
  return leaves;
}

const Outline kUnitSquareOutline = [](const Vec3& a, const Vec3& b) {
  return on_rectangle_outline(a, b, 0, 1, 0, 1);
};

TEST(ConformingMesh, HangingVerticesAreStitchedIn) {
  const Scene scene = make_scene({kUnitSquare});
  ASSERT_EQ(scene.patches.size(), 1u);
  Leaves leaves = one_hanging_level(scene);
  ASSERT_EQ(leaves.leaves.size(), 7u);
  leaves.sample([](const Vec3& p) { return Rgb(p.x); });
  const ConformingMesh mesh = build_conforming_mesh(scene, leaves.leaves, leaves.patch_begin);

  // A 3x3 grid of corners plus the quarter's 2 boundary midpoints, 2 hanging vertices and centre.
  EXPECT_EQ(mesh.positions.size(), 14u);
  expect_conforming(scene, mesh, leaves, kUnitSquareOutline);

  // (0.5, 0.25) touches the big right neighbour (area 1/4, value 0.75) along its edge and two small
  // leaves (area 1/16 each, value 0.375) at a corner: (0.1875 + 0.046875) / 0.375.
  const int hanging = find_vertex(mesh, {0.5, 0.25, 0});
  ASSERT_GE(hanging, 0);
  EXPECT_NEAR(mesh.radiosity[hanging].x, 0.625, 1e-15);
  ASSERT_GE(find_vertex(mesh, {0.25, 0.5, 0}), 0);
}

TEST(ConformingMesh, ConstantFieldIsReproducedEverywhere) {
  const Scene scene = make_scene({kUnitSquare, {{2, 0, 0}, {3, 0, 0}, {2.5, 1, 0}}});
  Leaves leaves;
  for (int p = 0; p < 2; ++p) {
    std::vector<Leaf> patch_leaves;
    refine(whole_patch(scene, p), 0,
           [](const Leaf& leaf, int depth) { return depth < 5 && glm::length(leaf_centre(leaf) - Vec3(0.3, 0.2, 0)) < 0.4; },
           patch_leaves);
    leaves.add_patch(patch_leaves);
  }
  const Rgb constant(0.25, 1.5, 3.0);
  leaves.sample([&](const Vec3&) { return constant; });
  const ConformingMesh mesh = build_conforming_mesh(scene, leaves.leaves, leaves.patch_begin);
  for (const Rgb& value : mesh.radiosity) expect_rgb_near(value, constant, 1e-14);
  for (int p = 0; p < 2; ++p) {
    for (double u = -0.1; u <= 1.1; u += 0.0625) {
      for (double v = -0.1; v <= 1.1; v += 0.0625) {
        expect_rgb_near(radiosity_at(mesh, p, Vec3(2 * p + u, v, 0.01)), constant, 1e-14);
      }
    }
  }
}

TEST(ConformingMesh, UniformSplitAveragesLinearFieldAtVertices) {
  const Scene scene = make_scene({kUnitSquare});
  Leaves leaves;
  leaves.add_patch(split(whole_patch(scene, 0)));
  leaves.sample(linear_field);
  const ConformingMesh mesh = build_conforming_mesh(scene, leaves.leaves, leaves.patch_begin);
  EXPECT_EQ(mesh.positions.size(), 9u);
  // The centre touches all four leaves, whose mean is the field at the centre.
  expect_rgb_near(mesh.radiosity[find_vertex(mesh, {0.5, 0.5, 0})], linear_field({0.5, 0.5, 0}), 1e-14);
  // An edge midpoint touches the two leaves beside it, centred at y = 0.25.
  expect_rgb_near(mesh.radiosity[find_vertex(mesh, {0.5, 0, 0})], linear_field({0.5, 0.25, 0}), 1e-14);
  // A corner touches one leaf.
  expect_rgb_near(mesh.radiosity[find_vertex(mesh, {1, 1, 0})], linear_field({0.75, 0.75, 0}), 1e-14);
  // Interpolation is exact at vertices and linear between them.
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    expect_rgb_near(radiosity_at(mesh, 0, mesh.positions[v]), mesh.radiosity[v], 1e-14);
  }
  const Rgb centre = mesh.radiosity[find_vertex(mesh, {0.5, 0.5, 0})];
  const Rgb edge = mesh.radiosity[find_vertex(mesh, {0.5, 0, 0})];
  expect_rgb_near(radiosity_at(mesh, 0, {0.5, 0.125, 0}), 0.75 * edge + 0.25 * centre, 1e-14);
}

TEST(ConformingMesh, RadiosityIsContinuousAcrossHangingEdges) {
  const Scene scene = make_scene({kUnitSquare});
  Leaves leaves = one_hanging_level(scene);
  leaves.sample(linear_field);
  const ConformingMesh mesh = build_conforming_mesh(scene, leaves.leaves, leaves.patch_begin);
  expect_continuous(mesh);
  // Along the big leaf's edge x = 0.5 that the small leaves split.
  for (double y = 0.01; y < 0.5; y += 0.02) {
    const Rgb left = radiosity_at(mesh, 0, {0.5 - 1e-11, y, 0});
    const Rgb right = radiosity_at(mesh, 0, {0.5 + 1e-11, y, 0});
    expect_rgb_near(left, right, 1e-9);
  }
}

TEST(ConformingMesh, GradedRefinementIsCrackFree) {
  const Scene scene = make_scene({kUnitSquare, {{2, 0, 0}, {3, 0, 0}, {2.3, 1, 0}}});
  Leaves leaves;
  for (int p = 0; p < 2; ++p) {
    const Vec3 focus = p == 0 ? Vec3(0.37, 0.61, 0) : Vec3(2.45, 0.3, 0);
    std::vector<Leaf> patch_leaves;
    refine(whole_patch(scene, p), 0,
           [&](const Leaf& leaf, int depth) {
             return depth < 7 && glm::length(leaf_centre(leaf) - focus) < 0.7 * std::pow(0.6, depth);
           },
           patch_leaves);
    leaves.add_patch(patch_leaves);
  }
  ASSERT_GT(leaves.leaves.size(), 100u);
  leaves.sample(linear_field);
  const ConformingMesh mesh = build_conforming_mesh(scene, leaves.leaves, leaves.patch_begin);
  const Vec3 a{2, 0, 0}, b{3, 0, 0}, c{2.3, 1, 0};
  const auto on_segment = [](const Vec3& p, const Vec3& from, const Vec3& to) {
    return glm::length(glm::cross(to - from, p - from)) < 1e-12 * glm::length(to - from);
  };
  expect_conforming(scene, mesh, leaves, [&](const Vec3& u, const Vec3& v) {
    if (u.x <= 1 && v.x <= 1) return on_rectangle_outline(u, v, 0, 1, 0, 1);
    return (on_segment(u, a, b) && on_segment(v, a, b)) || (on_segment(u, b, c) && on_segment(v, b, c)) ||
           (on_segment(u, c, a) && on_segment(v, c, a));
  });
  expect_continuous(mesh);
  for (const Rgb& value : mesh.radiosity) {
    EXPECT_TRUE(value.x >= 0 && value.y >= 0 && value.z >= 0 && std::isfinite(value.x + value.y + value.z));
  }
}

TEST(ConformingMesh, NegativeLeafRadiosityGivesNonNegativeVertices) {
  const Scene scene = make_scene({kUnitSquare});
  Leaves leaves;
  leaves.add_patch(split(whole_patch(scene, 0)));
  leaves.sample([](const Vec3& p) { return Rgb(p.x - 0.5, 1, 1); });
  const ConformingMesh mesh = build_conforming_mesh(scene, leaves.leaves, leaves.patch_begin);
  for (const Rgb& value : mesh.radiosity) EXPECT_GE(value.x, 0);
  // Negative values count as zero: the centre is the mean of 0, 0, 0.25 and 0.25.
  EXPECT_NEAR(mesh.radiosity[find_vertex(mesh, {0.5, 0.5, 0})].x, 0.125, 1e-15);
}

TEST(ConformingMesh, CoplanarPatchesSharingVerticesWeld) {
  const std::vector<std::vector<Vec3>> squares{kUnitSquare, {{1, 0, 0}, {2, 0, 0}, {2, 1, 0}, {1, 1, 0}}};
  const Scene scene = make_scene(squares, {{0, 1, 2, 3}, {1, 4, 5, 2}});
  ASSERT_EQ(scene.patches.size(), 2u);
  Leaves leaves;
  leaves.add_patch({whole_patch(scene, 0)});
  leaves.add_patch(split(whole_patch(scene, 1)));
  leaves.leaves[0].radiosity = Rgb(1);
  for (std::size_t i = 1; i < 5; ++i) leaves.leaves[i].radiosity = Rgb(3);
  const ConformingMesh mesh = build_conforming_mesh(scene, leaves.leaves, leaves.patch_begin);
  // The left square's 4 corners and the right square's 3x3 grid, sharing 2 corners.
  EXPECT_EQ(mesh.positions.size(), 11u);
  expect_conforming(scene, mesh, leaves,
                    [](const Vec3& a, const Vec3& b) { return on_rectangle_outline(a, b, 0, 2, 0, 1); });
  // Shared corner: the left square (area 1, value 1) and one right leaf (area 1/4, value 3).
  EXPECT_NEAR(mesh.radiosity[find_vertex(mesh, {1, 0, 0})].x, 1.75 / 1.25, 1e-15);
  // Hanging vertex on the shared edge: the left square and two right leaves.
  EXPECT_NEAR(mesh.radiosity[find_vertex(mesh, {1, 0.5, 0})].x, 2.5 / 1.5, 1e-15);
  for (double y = 0.01; y < 1; y += 0.03) {
    EXPECT_NEAR(radiosity_at(mesh, 0, {1 - 1e-11, y, 0}).x, radiosity_at(mesh, 1, {1 + 1e-11, y, 0}).x, 1e-9);
  }
}

TEST(ConformingMesh, PatchesWithoutSharedIdsOrMaterialStaySeparate) {
  const std::vector<std::vector<Vec3>> squares{kUnitSquare, {{1, 0, 0}, {2, 0, 0}, {2, 1, 0}, {1, 1, 0}}};
  const Scene unrelated = make_scene(squares);
  const Scene other_material = make_scene(squares, {{0, 1, 2, 3}, {1, 4, 5, 2}}, {0, 1});
  for (const Scene* scene : {&unrelated, &other_material}) {
    Leaves leaves;
    leaves.add_patch({whole_patch(*scene, 0)});
    leaves.add_patch({whole_patch(*scene, 1)});
    leaves.leaves[0].radiosity = Rgb(1);
    leaves.leaves[1].radiosity = Rgb(3);
    const ConformingMesh mesh = build_conforming_mesh(*scene, leaves.leaves, leaves.patch_begin);
    EXPECT_EQ(mesh.positions.size(), 8u);
    EXPECT_DOUBLE_EQ(radiosity_at(mesh, 0, {1, 0.5, 0}).x, 1);
    EXPECT_DOUBLE_EQ(radiosity_at(mesh, 1, {1, 0.5, 0}).x, 3);
  }
}

// A tilted parallelogram and a tilted triangle far from the origin, refined toward a point each so
// that their meshes have thousands of triangles, many of them thin fans around hanging vertices.
struct GradedTiltedScene {
  Scene scene;
  Leaves leaves;
  ConformingMesh mesh;
  std::vector<std::array<Vec3, 4>> outlines;  // each patch's corners

  GradedTiltedScene() {
    const Vec3 origin{1000.25, -300.5, 42.125};
    const Vec3 u{0.9, 0.35, -0.2}, v{-0.25, 0.6, 0.75};
    scene = make_scene({{origin, origin + u, origin + u + v, origin + v},
                        {origin + 1.5 * u, origin + 2.5 * u, origin + 1.8 * u + v}});
    for (int p = 0; p < 2; ++p) {
      const Patch& patch = scene.patches[p];
      outlines.push_back(patch.corners);
      const Vec3 focus = patch.corners[0] + 0.37 * (patch.corners[1] - patch.corners[0]) +
                         0.41 * (patch.corners[2] - patch.corners[1]);
      std::vector<Leaf> patch_leaves;
      refine(whole_patch(scene, p), 0,
             [&](const Leaf& leaf, int depth) {
               return depth < 9 && glm::length(leaf_centre(leaf) - focus) < 0.8 * std::pow(0.55, depth);
             },
             patch_leaves);
      leaves.add_patch(patch_leaves);
    }
    leaves.sample([&](const Vec3& p) { return linear_field(p - origin); });
    mesh = build_conforming_mesh(scene, leaves.leaves, leaves.patch_begin);
  }
};

void expect_same_bits(const Rgb& actual, const Rgb& expected, const Vec3& point) {
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(actual[c], expected[c]) << "channel " << c << " at (" << point.x << ", " << point.y << ", "
                                      << point.z << ")";
  }
}

TEST(PatchTriangleGrid, GivesTheBitsOfTheSearchOfEveryTriangle) {
  const GradedTiltedScene fixture;
  const ConformingMesh& mesh = fixture.mesh;
  ASSERT_EQ(mesh.patch_grid.size(), 2u);
  ASSERT_GE(mesh.patch_grid[0], 0) << "the refined parallelogram has a grid";
  ASSERT_GE(mesh.patch_grid[1], 0) << "the refined triangle has a grid";
  ConformingMesh without_grids = mesh;
  without_grids.patch_grid.clear();
  without_grids.grids.clear();

  std::vector<std::pair<int, Vec3>> points;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const int patch = mesh.triangle_patch[t];
    const std::array<int, 3>& tri = mesh.triangles[t];
    const Vec3 &a = mesh.positions[tri[0]], &b = mesh.positions[tri[1]], &c = mesh.positions[tri[2]];
    // Vertices, edge midpoints and an interior point: the shared edges are where triangles tie.
    for (const Vec3& p : {a, 0.5 * (a + b), 0.5 * (b + c), (a + b + c) / 3.0}) points.push_back({patch, p});
  }
  const Vec3 normal = fixture.scene.patches[0].normal;
  for (int patch = 0; patch < 2; ++patch) {
    const std::array<Vec3, 4>& corners = fixture.outlines[patch];
    const Vec3 centre = (corners[0] + corners[1] + corners[2]) / 3.0;
    for (int i = 0; i <= 40; ++i) {
      for (int j = 0; j <= 40; ++j) {
        // A lattice over and around the patch, in the plane and at heights up to far off it.
        const Vec3 in_plane =
            centre + (i / 20.0 - 1) * (corners[1] - corners[0]) + (j / 20.0 - 1) * (corners[2] - corners[1]);
        for (double height : {0.0, 1e-12, -3e-7, 0.01, -0.4, 50.0}) {
          points.push_back({patch, in_plane + height * normal});
        }
      }
    }
  }
  ASSERT_GT(points.size(), 20000u);
  for (const auto& [patch, point] : points) {
    expect_same_bits(radiosity_at(mesh, patch, point), radiosity_at(without_grids, patch, point), point);
  }
}

// The unit square's mesh made by hand with its vertices up to 1e-3 off the square's plane, so that a
// point well above it projects into triangles a cell away from where it stands.
TEST(PatchTriangleGrid, TrianglesTiltedOffThePlaneKeepTheirBits) {
  const Scene scene = make_scene({kUnitSquare});
  ConformingMesh mesh;
  const int cuts = 12;
  for (int j = 0; j <= cuts; ++j) {
    for (int i = 0; i <= cuts; ++i) {
      mesh.positions.push_back({double(i) / cuts, double(j) / cuts, 1e-3 * ((7 * i + 3 * j) % 5 - 2) / 2});
      mesh.radiosity.push_back(Rgb((i * j) % 4, (i + 2 * j) % 3, 1));
      mesh.vertex_patch.push_back(0);
    }
  }
  const auto index = [&](int i, int j) { return j * (cuts + 1) + i; };
  for (int j = 0; j < cuts; ++j) {
    for (int i = 0; i < cuts; ++i) {
      mesh.triangles.push_back({index(i, j), index(i + 1, j), index(i + 1, j + 1)});
      mesh.triangles.push_back({index(i, j), index(i + 1, j + 1), index(i, j + 1)});
    }
  }
  mesh.triangle_patch.assign(mesh.triangles.size(), 0);
  mesh.patch_triangle_begin = {0, mesh.triangles.size()};
  const ConformingMesh without_grids = mesh;
  index_patch_triangles(scene, mesh);
  for (int i = 0; i <= 100; ++i) {
    for (int j = 0; j <= 100; ++j) {
      for (double height : {0.0, 2e-4, 0.05, -0.4, 1.0, -2.0, 3.0}) {
        const Vec3 point{i / 100.0, j / 100.0, height};
        expect_same_bits(radiosity_at(mesh, 0, point), radiosity_at(without_grids, 0, point), point);
      }
    }
  }
}

TEST(PatchTriangleGrid, RangesThatMissTheScenesPatchesThrow) {
  const GradedTiltedScene fixture;
  ConformingMesh mesh = fixture.mesh;
  mesh.patch_triangle_begin.pop_back();
  EXPECT_THROW(index_patch_triangles(fixture.scene, mesh), Error);
}

// Floor (y = 0, facing +y) and wall (x = 0, facing +x) meeting along the z axis, sharing its vertices.
Scene floor_and_wall() {
  return make_scene({{{0, 0, 0}, {0, 0, 1}, {1, 0, 1}, {1, 0, 0}}, {{0, 0, 0}, {0, 1, 0}, {0, 1, 1}, {0, 0, 1}}},
                    {{0, 1, 2, 3}, {0, 4, 5, 1}});
}

TEST(ConformingMesh, FloorAndWallDoNotWeld) {
  const Scene scene = floor_and_wall();
  ASSERT_EQ(scene.patches.size(), 2u);
  Leaves leaves;
  leaves.add_patch({whole_patch(scene, 0)});
  leaves.add_patch({whole_patch(scene, 1)});
  leaves.leaves[0].radiosity = Rgb(0.2, 0.4, 0.6);
  leaves.leaves[1].radiosity = Rgb(5, 0, 1);
  const ConformingMesh mesh = build_conforming_mesh(scene, leaves.leaves, leaves.patch_begin);
  EXPECT_EQ(mesh.positions.size(), 8u);
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    expect_rgb_near(mesh.radiosity[v], leaves.leaves[mesh.vertex_patch[v]].radiosity, 1e-15);
  }
}

TEST(LocatePatch, FindsThePatchOnTheFacedSide) {
  const Scene scene = floor_and_wall();
  const Vec3 up{0, 1, 0}, east{1, 0, 0};
  EXPECT_EQ(locate_patch(scene, {0.5, 0.001, 0.5}, up, 0.01), 0);
  EXPECT_EQ(locate_patch(scene, {0.001, 0.5, 0.5}, east, 0.01), 1);
  // In the corner the normal decides; with a normal between both, the nearer plane wins.
  EXPECT_EQ(locate_patch(scene, {0.002, 0.003, 0.5}, up, 0.01), 0);
  EXPECT_EQ(locate_patch(scene, {0.002, 0.003, 0.5}, east, 0.01), 1);
  EXPECT_EQ(locate_patch(scene, {0.002, 0.003, 0.5}, up + east, 0.01), 1);
  // Beyond the outline, or just behind the plane, but within max_distance.
  EXPECT_EQ(locate_patch(scene, {1.005, 0, 0.5}, up, 0.01), 0);
  EXPECT_EQ(locate_patch(scene, {0.5, -0.005, 0.5}, up, 0.01), 0);
}

TEST(LocatePatch, RejectsBackSideFarAndOutsidePoints) {
  const Scene scene = floor_and_wall();
  const Vec3 up{0, 1, 0};
  EXPECT_FALSE(locate_patch(scene, {0.5, 0.001, 0.5}, -up, 0.01).has_value());
  EXPECT_FALSE(locate_patch(scene, {0.5, -0.005, 0.5}, -up, 0.01).has_value());
  EXPECT_FALSE(locate_patch(scene, {0.5, 0.02, 0.5}, up, 0.01).has_value());
  EXPECT_FALSE(locate_patch(scene, {0.5, -0.02, 0.5}, up, 0.01).has_value());
  EXPECT_FALSE(locate_patch(scene, {1.02, 0, 0.5}, up, 0.01).has_value());
  // Tilted by 70 degrees from the floor's normal: too far from facing it.
  EXPECT_FALSE(locate_patch(scene, {0.5, 0.001, 0.5}, {std::sin(1.2217), std::cos(1.2217), 0}, 0.01).has_value());
}

TEST(LocatePatch, NearestParallelPatchWins) {
  const Scene scene = make_scene({{{0, 0, 0}, {0, 0, 1}, {1, 0, 1}, {1, 0, 0}},
                                  {{0, 0.004, 0}, {0, 0.004, 1}, {1, 0.004, 1}, {1, 0.004, 0}}});
  EXPECT_EQ(locate_patch(scene, {0.5, 0.003, 0.5}, {0, 1, 0}, 0.01), 1);
  EXPECT_EQ(locate_patch(scene, {0.5, 0.001, 0.5}, {0, 1, 0}, 0.01), 0);
}

TEST(Solution, ObjectMeanRadiosityIsAreaWeighted) {
  Scene scene;
  scene.add_material(Material{});
  const int room = scene.add_object("room");
  const int wall_object = scene.add_object("wall");
  scene.add_object("empty");
  scene.add_polygon(kUnitSquare, 0, room);
  scene.add_polygon({{1, 0, 0}, {3, 0, 0}, {3, 1, 0}, {1, 1, 0}}, 0, room);
  scene.add_polygon({{0, 0, 0}, {0, 1, 0}, {0, 1, 1}, {0, 0, 1}}, 0, wall_object);
  scene.update_bounds();
  ASSERT_EQ(scene.patches.size(), 3u);

  Solution solution;
  solution.scene = &scene;
  Leaves leaves;
  std::vector<Leaf> quarters = split(whole_patch(scene, 0));
  for (int i = 0; i < 4; ++i) quarters[i].radiosity = Rgb(i + 1.0);
  leaves.add_patch(quarters);
  leaves.add_patch({whole_patch(scene, 1)});
  leaves.add_patch({whole_patch(scene, 2)});
  leaves.leaves[4].radiosity = Rgb(4);
  leaves.leaves[5].radiosity = Rgb(7, 0, 2);
  solution.leaves = leaves.leaves;
  solution.patch_leaf_begin = leaves.patch_begin;

  double area = 0;
  // (1 + 2 + 3 + 4) / 4 over area 1, and 4 over area 2.
  expect_rgb_near(solution.object_mean_radiosity(room, &area), Rgb(10.5 / 3), 1e-15);
  EXPECT_NEAR(area, 3, 1e-15);
  expect_rgb_near(solution.object_mean_radiosity(wall_object, &area), Rgb(7, 0, 2), 1e-15);
  EXPECT_NEAR(area, 1, 1e-15);
  expect_rgb_near(solution.object_mean_radiosity(2, &area), Rgb(0), 0);
  EXPECT_EQ(area, 0);
}

}  // namespace
}  // namespace penumbra

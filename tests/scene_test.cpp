// The scene loader: polygons become planar patches with exact areas and winding normals, and every
// malformed input is reported with its file and line.
#include "solver/scene/scene.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include "solver/errors.h"

namespace penumbra {
namespace {

namespace fs = std::filesystem;

constexpr double kTight = 1e-12;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

double cross2d(const Vec2& a, const Vec2& b) { return a.x * b.y - a.y * b.x; }

// Point in polygon by the crossing rule, independent of any triangulation.
bool inside(const std::vector<Vec2>& polygon, const Vec2& p) {
  bool in = false;
  for (std::size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    const Vec2 &a = polygon[i], &b = polygon[j];
    if ((a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x) in = !in;
  }
  return in;
}

double total_area(const Scene& scene) {
  double sum = 0;
  for (const Patch& p : scene.patches) sum += p.area;
  return sum;
}

// A directory of its own per test, removed afterwards, for OBJ and MTL files written by the test.
class SceneFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    // The process id keeps runs from different build trees apart.
    dir_ = fs::temp_directory_path() /
           fmt::format("penumbra_scene_test_{}_{}", ::getpid(),
                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path write(const std::string& name, const std::string& text) const {
    const fs::path path = dir_ / name;
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }

  // A lamp material, for scenes that must load rather than stop with NothingToBake.
  fs::path write_lamp_mtl() const { return write("lamp.mtl", "newmtl lamp\nKd 0 0 0\nKe 1 1 1\n"); }

  fs::path dir_;
};

struct Thrown {
  bool thrown = false;
  bool nothing_to_bake = false;
  std::string file;
  int line = -1;
  std::string message;
};

Thrown error_of_loading(const fs::path& obj) {
  try {
    load_obj(obj);
  } catch (const NothingToBake& e) {
    return {true, true, e.file(), e.line(), e.what()};
  } catch (const InputError& e) {
    return {true, false, e.file(), e.line(), e.what()};
  }
  return {};
}

// --- polygons built in code -------------------------------------------------------------------

TEST(ScenePolygon, PlanarConvexQuadStaysOnePatchWithAreaAndWindingNormal) {
  Scene scene;
  scene.add_polygon({{0, 0, 2}, {1, 0, 2}, {1, 1, 2}, {0, 1, 2}}, 0, 0);
  scene.add_polygon({{0, 1, 2}, {1, 1, 2}, {1, 0, 2}, {0, 0, 2}}, 0, 0);  // clockwise from +z
  ASSERT_EQ(scene.patches.size(), 2u);
  for (const Patch& p : scene.patches) {
    EXPECT_EQ(p.corner_count, 4);
    EXPECT_NEAR(p.area, 1.0, kTight);
    EXPECT_FALSE(p.has_uv);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(p.vertex_ids[i], -1);
  }
  EXPECT_NEAR(glm::distance(scene.patches[0].normal, Vec3(0, 0, 1)), 0.0, kTight);
  EXPECT_NEAR(glm::distance(scene.patches[1].normal, Vec3(0, 0, -1)), 0.0, kTight);
  EXPECT_TRUE(scene.warnings.empty());
}

TEST(ScenePolygon, QuadWithinPlanarToleranceStaysWhole) {
  Scene scene;
  scene.add_polygon({{0, 0, 0}, {1, 0, 0}, {1, 1, 1e-9}, {0, 1, 0}}, 0, 0);
  ASSERT_EQ(scene.patches.size(), 1u);
  EXPECT_EQ(scene.patches[0].corner_count, 4);
}

TEST(ScenePolygon, TrapezoidCentroidIsTheAreaCentroid) {
  // Bottom a = 3, top b = 1, height 1: the centroid lies h (a + 2b) / (3 (a + b)) = 5/12 above the base.
  Scene scene;
  scene.add_polygon({{0, 0, 0}, {3, 0, 0}, {2, 1, 0}, {1, 1, 0}}, 0, 0);
  ASSERT_EQ(scene.patches.size(), 1u);
  EXPECT_NEAR(scene.patches[0].area, 2.0, kTight);
  EXPECT_NEAR(glm::distance(scene.patches[0].centroid(), Vec3(1.5, 5.0 / 12.0, 0)), 0.0, kTight);
}

TEST(ScenePolygon, NonPlanarQuadSplitsAlongItsShorterDiagonal) {
  // Diagonal 1-3 (length sqrt 2) is shorter than 0-2 (sqrt 3): triangles (0,1,3) of area 1/2 and
  // (1,2,3) with edge vectors (0,1,1) and (-1,1,0), of area |(-1,-1,1)| / 2 = sqrt(3) / 2.
  const std::vector<Vec3> quad{{0, 0, 0}, {1, 0, 0}, {1, 1, 1}, {0, 1, 0}};
  Scene scene;
  scene.add_polygon(quad, 0, 0, 7, {10, 11, 12, 13});
  ASSERT_EQ(scene.patches.size(), 2u);
  EXPECT_NEAR(total_area(scene), 0.5 + std::sqrt(3.0) / 2, kTight);
  EXPECT_TRUE(scene.warnings.empty());
  for (const Patch& p : scene.patches) {
    EXPECT_EQ(p.corner_count, 3);
    EXPECT_EQ(p.line, 7);
    EXPECT_GT(p.normal.z, 0.0);
    const Vec3 winding = glm::cross(p.corners[1] - p.corners[0], p.corners[2] - p.corners[0]);
    EXPECT_NEAR(glm::length(winding) / 2, p.area, kTight);
    EXPECT_NEAR(glm::distance(glm::normalize(winding), p.normal), 0.0, kTight);
    for (int i = 0; i < 3; ++i) {
      const auto source = std::find(quad.begin(), quad.end(), p.corners[i]) - quad.begin();
      EXPECT_EQ(p.vertex_ids[i], 10 + source);
    }
    EXPECT_FALSE(std::find(p.corners.begin(), p.corners.begin() + 3, quad[0]) != p.corners.begin() + 3 &&
                 std::find(p.corners.begin(), p.corners.begin() + 3, quad[2]) != p.corners.begin() + 3)
        << "the split runs along the longer diagonal 0-2";
  }
}

TEST(ScenePolygon, ConcaveQuadIsCutThroughItsReflexCorner) {
  // An arrowhead: the triangle (0,0) (2,0) (1,2) of area 2 less the notch (0,0) (2,0) (1,0.5) of area 1/2.
  Scene scene;
  scene.add_polygon({{0, 0, 0}, {1, 0.5, 0}, {2, 0, 0}, {1, 2, 0}}, 0, 0);
  ASSERT_EQ(scene.patches.size(), 2u);
  EXPECT_NEAR(total_area(scene), 1.5, kTight);
  for (const Patch& p : scene.patches) EXPECT_NEAR(glm::distance(p.normal, Vec3(0, 0, 1)), 0.0, kTight);
}

TEST(ScenePolygon, ConcaveLShapedHexagonIsTriangulatedInsideItsOutline) {
  // A 2x2 square less its upper right unit square: area 3.
  Scene scene;
  scene.add_polygon({{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {1, 1, 0}, {1, 2, 0}, {0, 2, 0}}, 3, 5, 12);
  ASSERT_EQ(scene.patches.size(), 4u);
  EXPECT_NEAR(total_area(scene), 3.0, kTight);
  for (const Patch& p : scene.patches) {
    EXPECT_EQ(p.corner_count, 3);
    EXPECT_EQ(p.material, 3);
    EXPECT_EQ(p.object, 5);
    EXPECT_NEAR(glm::distance(p.normal, Vec3(0, 0, 1)), 0.0, kTight);
    const Vec3 c = p.centroid();
    EXPECT_FALSE(c.x > 1 && c.y > 1) << "a triangle covers the missing square";
  }
}

TEST(ScenePolygon, TiltedPentagonKeepsAreaAndPlaneNormal) {
  // A house outline: a 2x1 rectangle under a roof triangle of base 2 and height 1, area 3, turned
  // by 30 degrees about the x axis so that its plane is not axis-aligned.
  const double c = std::cos(M_PI / 6), s = std::sin(M_PI / 6);
  const auto turned = [&](double x, double y) { return Vec3(x, c * y, s * y); };
  Scene scene;
  scene.add_polygon({turned(0, 0), turned(2, 0), turned(2, 1), turned(1, 2), turned(0, 1)}, 0, 0);
  ASSERT_EQ(scene.patches.size(), 3u);
  EXPECT_NEAR(total_area(scene), 3.0, kTight);
  const Vec3 plane_normal = glm::cross(turned(1, 0), turned(0, 1));
  for (const Patch& p : scene.patches) EXPECT_NEAR(glm::distance(p.normal, plane_normal), 0.0, kTight);
}

// Star-shaped polygons (one corner per angular sector, random radius) are simple and mostly concave;
// the shoelace formula gives their area independently of the triangulation.
TEST(ScenePolygon, RandomStarPolygonsTriangulateToTheirShoelaceArea) {
  std::mt19937 random(20240611);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 5 + trial % 40;
    std::vector<Vec2> outline;
    for (int i = 0; i < n; ++i) {
      const double angle = (i + 0.1 + 0.8 * unit(random)) * 2 * M_PI / n;
      const double radius = 0.2 + 0.8 * unit(random);
      outline.emplace_back(radius * std::cos(angle), radius * std::sin(angle));
    }
    double shoelace = 0;
    for (int i = 0; i < n; ++i) shoelace += cross2d(outline[i], outline[(i + 1) % n]) / 2;
    // Place the outline in a tilted plane far from the origin.
    const Vec3 axis_u = glm::normalize(Vec3(1, unit(random), 0.3));
    const Vec3 axis_v = glm::normalize(glm::cross(Vec3(0.2, unit(random), 1), axis_u));
    const Vec3 origin(100, -50, 7);
    std::vector<Vec3> corners;
    for (const Vec2& p : outline) corners.push_back(origin + p.x * axis_u + p.y * axis_v);
    Scene scene;
    scene.add_polygon(corners, 0, 0);
    EXPECT_LE(scene.patches.size(), static_cast<std::size_t>(n - 2));
    EXPECT_NEAR(total_area(scene), shoelace, 1e-9) << "trial " << trial;
    EXPECT_TRUE(scene.warnings.empty()) << "trial " << trial;
    const Vec3 plane_normal = glm::cross(axis_u, axis_v);
    for (const Patch& p : scene.patches) {
      EXPECT_NEAR(glm::distance(p.normal, plane_normal), 0.0, 1e-9) << "trial " << trial;
      const Vec3 c = p.centroid() - origin;
      EXPECT_TRUE(inside(outline, Vec2(glm::dot(c, axis_u), glm::dot(c, axis_v)))) << "trial " << trial;
    }
  }
}

TEST(ScenePolygon, DegeneratePolygonsAreDroppedWithAWarning) {
  Scene scene;
  scene.add_polygon({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}, 0, 0, 4);      // collinear
  scene.add_polygon({{0, 0, 0}, {0, 0, 0}, {1, 1, 1}}, 0, 0, 5);      // two distinct corners
  scene.add_polygon({{0, 0, 0}, {1, 0, 0}, {1, 1e-7, 0}}, 0, 0, 6);   // a thin sliver, area 5e-8: kept
  scene.add_polygon({{0, 0, 0}, {1, 0, 0}, {1, 1e-13, 0}}, 0, 0, 7);  // area 5e-14 < 1e-12 x size^2
  ASSERT_EQ(scene.patches.size(), 1u);
  EXPECT_EQ(scene.patches[0].line, 6);
  ASSERT_EQ(scene.warnings.size(), 3u);
  EXPECT_TRUE(contains(scene.warnings[0], "zero area"));
  EXPECT_TRUE(contains(scene.warnings[1], "fewer than 3 distinct corners"));
  for (const Patch& p : scene.patches) EXPECT_TRUE(std::isfinite(p.normal.x) && std::isfinite(p.area));
}

TEST(ScenePolygon, CollinearCornerOfAPolygonLeavesNoZeroAreaTriangle) {
  // A unit square with an extra corner in the middle of its bottom edge.
  Scene scene;
  scene.add_polygon({{0, 0, 0}, {0.5, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, 0, 0);
  EXPECT_NEAR(total_area(scene), 1.0, kTight);
  for (const Patch& p : scene.patches) EXPECT_GT(p.area, 1e-3);
  EXPECT_TRUE(scene.warnings.empty());
}

TEST(ScenePolygon, SelfIntersectingPolygonStaysFiniteAndIsReported) {
  // A bow tie with lobes of area 2 and 1: the larger lobe runs clockwise.
  Scene scene;
  scene.add_polygon({{0, 0, 0}, {2, 2, 0}, {2, 0, 0}, {0, 1, 0}}, 0, 0, 9);
  ASSERT_FALSE(scene.warnings.empty());
  EXPECT_TRUE(contains(scene.warnings[0], "self-intersecting"));
  for (const Patch& p : scene.patches) {
    EXPECT_TRUE(std::isfinite(p.area) && p.area > 0);
    EXPECT_NEAR(glm::length(p.normal), 1.0, kTight);
  }
  Scene huge;
  huge.add_polygon({{0, 0, 0}, {1e300, 0, 0}, {0, 1e300, 0}}, 0, 0);
  EXPECT_TRUE(huge.patches.empty());
  EXPECT_EQ(huge.warnings.size(), 1u);
}

TEST(ScenePolygon, UvsAreKeptOnlyWhenEveryCornerHasOne) {
  Scene scene;
  scene.add_polygon({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, 0, 0, 0, {}, {{0, 0}, {1, 0}, {0, 1}});
  scene.add_polygon({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, 0, 0, 0, {}, {{0, 0}, {1, 0}});
  ASSERT_EQ(scene.patches.size(), 2u);
  EXPECT_TRUE(scene.patches[0].has_uv);
  EXPECT_EQ(scene.patches[0].uv[1], Vec2(1, 0));
  EXPECT_FALSE(scene.patches[1].has_uv);
}

TEST(SceneBounds, CoverEveryCorner) {
  Scene scene;
  scene.add_polygon({{-1, 0, 0}, {1, 0, 0}, {0, 2, 0}}, 0, 0);
  scene.add_polygon({{0, 0, -3}, {1, 0, -3}, {1, 1, 4}, {0, 1, 4}}, 0, 0);
  scene.update_bounds();
  EXPECT_EQ(scene.bounds_min, Vec3(-1, 0, -3));
  EXPECT_EQ(scene.bounds_max, Vec3(1, 2, 4));
  EXPECT_NEAR(scene.size(), std::sqrt(4.0 + 4.0 + 49.0), kTight);
}

// --- OBJ files --------------------------------------------------------------------------------

TEST(SceneFixture, ReadsMaterialsObjectsAndQuadsOfTheFixture) {
  const Scene scene = load_obj(fs::path(PENUMBRA_SOURCE_DIR) / "tests/data/scenes/lit_room.obj");
  ASSERT_EQ(scene.patches.size(), 3u);
  ASSERT_EQ(scene.objects.size(), 3u);
  EXPECT_TRUE(scene.warnings.empty());
  EXPECT_EQ(scene.positions.size(), 10u);
  EXPECT_EQ(scene.positions[6], Vec3(0.5, 1, -1));
  const Patch& floor = scene.patches[0];
  const Patch& wall = scene.patches[1];
  const Patch& lamp = scene.patches[2];
  EXPECT_EQ(scene.objects[floor.object].name, "Floor");
  EXPECT_EQ(scene.objects[wall.object].name, "Wall");
  EXPECT_EQ(scene.objects[lamp.object].name, "Lamp");
  EXPECT_EQ(floor.corner_count, 4);
  EXPECT_NEAR(floor.area, 6.0, kTight);
  EXPECT_NEAR(wall.area, 2.0, kTight);
  EXPECT_NEAR(lamp.area, 1.0, kTight);
  EXPECT_EQ(floor.normal, Vec3(0, 1, 0));
  EXPECT_EQ(wall.normal, Vec3(0, 0, 1));
  EXPECT_EQ(lamp.normal, Vec3(0, -1, 0));
  EXPECT_EQ(floor.line, 15);
  EXPECT_EQ(floor.vertex_ids[2], 2);

  const Material& paint = scene.material_of(floor);
  EXPECT_EQ(paint.name, "paint");
  EXPECT_EQ(paint.reflectance, Rgb(0.25, 0.5, 0.75));
  EXPECT_EQ(paint.emission, Rgb(0.0));
  EXPECT_EQ(paint.line, 2);
  EXPECT_EQ(scene.material_of(wall).reflectance, Rgb(0.3));  // "Kd 0.3" alone is grey
  const Material& lamp_material = scene.material_of(lamp);
  EXPECT_EQ(lamp_material.emission, Rgb(2, 3, 4));
  EXPECT_TRUE(lamp_material.is_emitter());
  EXPECT_EQ(lamp_material.line, 8);
  EXPECT_TRUE(scene.has_emitter());
  EXPECT_EQ(scene.bounds_min, Vec3(0, 0, -3));
  EXPECT_EQ(scene.bounds_max, Vec3(2, 1, 0));
}

TEST_F(SceneFiles, ObjectNamesComeFromOThenGThenTheFileStem) {
  write_lamp_mtl();
  const fs::path obj = write("named.obj",
                             "mtllib lamp.mtl\n"
                             "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                             "usemtl lamp\n"
                             "f 1 2 3 4\n"  // no o or g yet: the file stem
                             "g Walls\n"
                             "f 1 2 3 4\n"
                             "o Lamp\n"
                             "f 1 2 3 4\n"
                             "g shade\n"  // o wins over g
                             "f 1 2 3 4\n"
                             "o Walls\n"  // the same name: the same object
                             "f 1 2 3 4\n");
  const Scene scene = load_obj(obj);
  ASSERT_EQ(scene.patches.size(), 5u);
  ASSERT_EQ(scene.objects.size(), 3u);
  const auto name_of = [&](int i) { return scene.objects[scene.patches[i].object].name; };
  EXPECT_EQ(name_of(0), "named");
  EXPECT_EQ(name_of(1), "Walls");
  EXPECT_EQ(name_of(2), "Lamp");
  EXPECT_EQ(name_of(3), "Lamp");
  EXPECT_EQ(name_of(4), "Walls");
  EXPECT_EQ(scene.patches[1].object, scene.patches[4].object);
}

TEST_F(SceneFiles, PolygonsOfAnObjFileKeepTheirLineAndExactArea) {
  write_lamp_mtl();
  const fs::path obj = write("shapes.obj",
                             "mtllib lamp.mtl\n"
                             "usemtl lamp\n"
                             "v 0 0 0\nv 2 0 0\nv 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\n"
                             "vt 0 0\nvt 1 0\nvt 1 1\n"
                             "f 1 2 3 4 5 6\n"     // line 12: the L hexagon, area 3
                             "f 1/1 2/2 3/3\n"     // line 13: a triangle with uvs
                             "f -6/1 -5/2 -4\n");  // line 14: relative indices, a corner without uv
  const Scene scene = load_obj(obj);
  ASSERT_EQ(scene.patches.size(), 6u);
  double hexagon_area = 0;
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(scene.patches[i].line, 12);
    hexagon_area += scene.patches[i].area;
  }
  EXPECT_NEAR(hexagon_area, 3.0, kTight);
  EXPECT_EQ(scene.patches[4].line, 13);
  EXPECT_TRUE(scene.patches[4].has_uv);
  EXPECT_EQ(scene.patches[4].uv[2], Vec2(1, 1));
  EXPECT_NEAR(scene.patches[4].area, 1.0, kTight);
  EXPECT_EQ(scene.patches[5].line, 14);
  EXPECT_FALSE(scene.patches[5].has_uv);
  EXPECT_EQ(scene.patches[5].vertex_ids[0], 0);
}

TEST_F(SceneFiles, DegenerateFaceIsDroppedWithAWarningNamingItsLine) {
  write_lamp_mtl();
  const fs::path obj = write("degenerate.obj",
                             "mtllib lamp.mtl\nusemtl lamp\n"
                             "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 2 0 0\n"
                             "f 1 2 3\n"
                             "f 1 2 4\n");  // line 8: three collinear corners
  const Scene scene = load_obj(obj);
  ASSERT_EQ(scene.patches.size(), 1u);
  ASSERT_EQ(scene.warnings.size(), 1u);
  EXPECT_TRUE(contains(scene.warnings[0], obj.string() + ":8:")) << scene.warnings[0];
  EXPECT_TRUE(contains(scene.warnings[0], "zero area"));
}

TEST_F(SceneFiles, MissingMtlGivesAWarningAndTheDefaultMaterial) {
  write_lamp_mtl();
  const fs::path obj = write("missing_mtl.obj",
                             "mtllib absent.mtl\n"
                             "mtllib lamp.mtl\n"
                             "v 0 0 0\nv 1 0 0\nv 1 1 0\n"
                             "f 1 2 3\n"       // before any usemtl
                             "usemtl white\n"  // line 7: defined in the missing file
                             "f 1 2 3\n"
                             "usemtl lamp\n"
                             "f 1 2 3\n");
  const Scene scene = load_obj(obj);
  ASSERT_EQ(scene.patches.size(), 3u);
  ASSERT_FALSE(scene.warnings.empty());
  EXPECT_TRUE(contains(scene.warnings[0], obj.string() + ":1:")) << scene.warnings[0];
  EXPECT_TRUE(contains(scene.warnings[0], "absent.mtl"));
  for (int i = 0; i < 2; ++i) {
    const Material& m = scene.material_of(scene.patches[i]);
    EXPECT_EQ(m.name, "default");
    EXPECT_EQ(m.reflectance, Rgb(0.5));
    EXPECT_FALSE(m.is_emitter());
  }
  EXPECT_EQ(scene.material_of(scene.patches[2]).name, "lamp");
  bool warned_about_white = false;
  for (const std::string& w : scene.warnings)
    warned_about_white |= contains(w, ":7:") && contains(w, "'white'");
  EXPECT_TRUE(warned_about_white);
}

TEST_F(SceneFiles, UnsimulatedMtlParametersAreNamedInOneWarningWithTheirFirstLines) {
  const fs::path mtl = write("shiny.mtl",
                             "# a material as Blender writes it\n"
                             "newmtl lamp\n"
                             "Ns 250\n"             // line 3
                             "Ka 1 1 1\n"
                             "Kd 0.5 0.5 0.5\n"
                             "Ks 0.5 0.5 0.5\n"     // line 6
                             "Ke 1 1 1\n"
                             "Ni 1.45\n"
                             "d 1\n"
                             "illum 2\n"            // line 10
                             "newmtl glass\n"
                             "Kd 0.1 0.1 0.1\n"
                             "Ns 10\n"              // used again: named once, at line 3
                             "Tr 0.5\n"
                             "Tf 1 1 1\n"
                             "map_Kd wood.png\n"    // line 16
                             "bump wood_bump.png\n"
                             "disp wood_disp.png\n"
                             "refl sky.png\n");
  const fs::path obj = write("shiny.obj", "mtllib shiny.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nusemtl lamp\nf 1 2 3\n");
  const Scene scene = load_obj(obj);
  ASSERT_EQ(scene.warnings.size(), 1u);
  EXPECT_EQ(scene.warnings[0],
            mtl.string() +
                ":3: ignored (Penumbra simulates diffuse reflection Kd and emission Ke only): Ns (line 3), Ka (line 4), "
                "Ks (line 6), Ni (line 8), d (line 9), illum (line 10), Tr (line 14), Tf (line 15), map_Kd (line 16), "
                "bump (line 17), disp (line 18), refl (line 19)");
}

TEST_F(SceneFiles, AnMtlOfKdAndKeOnlyGivesNoWarning) {
  write("plain.mtl", "# comment\nnewmtl lamp\nKd 0 0 0\nKe 1 1 1\n\nnewmtl grey\nKd 0.5\n");
  const fs::path obj = write("plain.obj", "mtllib plain.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nusemtl lamp\nf 1 2 3\n");
  EXPECT_TRUE(load_obj(obj).warnings.empty());
}

TEST_F(SceneFiles, MissingFileIsAnInputErrorWithoutLine) {
  const Thrown e = error_of_loading(dir_ / "nowhere.obj");
  ASSERT_TRUE(e.thrown);
  EXPECT_FALSE(e.nothing_to_bake);
  EXPECT_EQ(e.line, 0);
  EXPECT_TRUE(contains(e.message, (dir_ / "nowhere.obj").string())) << e.message;
}

TEST_F(SceneFiles, OutOfRangeIndexNamesItsLine) {
  write_lamp_mtl();
  const fs::path obj = write("range.obj",
                             "mtllib lamp.mtl\nusemtl lamp\n"
                             "v 0 0 0\nv 1 0 0\nv 1 1 0\n"
                             "f 1 2 3\n"
                             "f 1 2 7\n");  // line 7
  const Thrown e = error_of_loading(obj);
  ASSERT_TRUE(e.thrown);
  EXPECT_FALSE(e.nothing_to_bake);
  EXPECT_EQ(e.line, 7);
  EXPECT_TRUE(contains(e.message, obj.string() + ":7:")) << e.message;
  EXPECT_TRUE(contains(e.message, "'7'")) << e.message;

  const Thrown relative = error_of_loading(write("relative.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf -1 -2 -4\n"));
  EXPECT_EQ(relative.line, 4);
  EXPECT_TRUE(contains(relative.message, "'-4'")) << relative.message;
}

TEST_F(SceneFiles, ZeroIndexIsRejectedWithItsLine) {
  const Thrown e = error_of_loading(write("zero.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\n\nf 0 1 2\n"));
  ASSERT_TRUE(e.thrown);
  EXPECT_FALSE(e.nothing_to_bake);
  EXPECT_EQ(e.line, 5) << e.message;
}

TEST_F(SceneFiles, FaceWithTwoVerticesIsRejectedWithItsLine) {
  const Thrown e = error_of_loading(write("short.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n"));
  EXPECT_EQ(e.line, 3) << e.message;
  EXPECT_FALSE(e.nothing_to_bake);
  EXPECT_TRUE(contains(e.message, "at least 3")) << e.message;
}

TEST_F(SceneFiles, NanCoordinateNamesItsLine) {
  const Thrown e = error_of_loading(write("nan.obj", "# a comment\nv 0 0 0\nv 1 nan 0\nv 1 1 0\nf 1 2 3\n"));
  ASSERT_TRUE(e.thrown);
  EXPECT_FALSE(e.nothing_to_bake);
  EXPECT_EQ(e.line, 3);
  EXPECT_TRUE(contains(e.message, ":3:") && contains(e.message, "'nan'")) << e.message;

  const Thrown infinite = error_of_loading(write("inf.obj", "v 0 0 0\r\nv 1 0 0\r\nv 1 1 -inf\r\n"));
  EXPECT_EQ(infinite.line, 3) << infinite.message;  // CRLF line ends count as one
}

TEST_F(SceneFiles, UnparseableCoordinateNamesItsLine) {
  const Thrown e = error_of_loading(write("garbage.obj", "v 0 0 0\nv 1 x 0\n"));
  EXPECT_EQ(e.line, 2);
  EXPECT_TRUE(contains(e.message, "'x' is not a number")) << e.message;

  const Thrown short_vertex = error_of_loading(write("two.obj", "v 0 0\n"));
  EXPECT_EQ(short_vertex.line, 1);
  EXPECT_TRUE(contains(short_vertex.message, "3 coordinates")) << short_vertex.message;
}

TEST_F(SceneFiles, ReflectanceOfOneIsRejectedAtItsNewmtlLine) {
  const fs::path mtl =
      write("bright.mtl", "# too bright\nnewmtl lamp\nKe 1 1 1\n\nnewmtl white\nKd 1.0 0.5 0.5\n");
  const Thrown e =
      error_of_loading(write("bright.obj", "mtllib bright.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n"));
  ASSERT_TRUE(e.thrown);
  EXPECT_FALSE(e.nothing_to_bake);
  EXPECT_EQ(e.file, mtl.string());
  EXPECT_EQ(e.line, 5);
  EXPECT_TRUE(contains(e.message, "material 'white': Kd 1 must be in [0, 1)")) << e.message;
}

TEST_F(SceneFiles, NegativeKdOrKeIsRejectedAtItsNewmtlLine) {
  write("dark.mtl", "newmtl lamp\nKd 0.2 0.2 0.2\nKe 1 -0.5 1\n");
  const Thrown e =
      error_of_loading(write("dark.obj", "mtllib dark.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n"));
  EXPECT_EQ(e.line, 1);
  EXPECT_TRUE(contains(e.message, "dark.mtl:1:") && contains(e.message, "Ke -0.5")) << e.message;

  write("negative.mtl", "newmtl lamp\nKe 1 1 1\nnewmtl soot\nKd -0.1\n");
  const Thrown kd =
      error_of_loading(write("negative.obj", "mtllib negative.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n"));
  EXPECT_EQ(kd.line, 3);
  EXPECT_TRUE(contains(kd.message, "material 'soot': Kd -0.1")) << kd.message;
}

TEST_F(SceneFiles, SceneWithoutEmitterIsNothingToBake) {
  write("grey.mtl", "newmtl grey\nKd 0.5 0.5 0.5\n");
  const Thrown e = error_of_loading(
      write("dark_room.obj", "mtllib grey.mtl\nusemtl grey\nv 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n"));
  ASSERT_TRUE(e.thrown);
  EXPECT_TRUE(e.nothing_to_bake);
  EXPECT_EQ(e.line, 0);
  EXPECT_TRUE(contains(e.message, "no emitter (no material with Ke > 0): nothing to bake")) << e.message;
}

TEST_F(SceneFiles, EmptyFileOrOnlyDegenerateFacesIsNothingToBake) {
  const Thrown empty = error_of_loading(write("empty.obj", ""));
  ASSERT_TRUE(empty.thrown);
  EXPECT_TRUE(empty.nothing_to_bake);
  EXPECT_EQ(empty.line, 0);
  EXPECT_TRUE(contains(empty.message, "no surface with area: nothing to bake")) << empty.message;

  write_lamp_mtl();
  const Thrown flat = error_of_loading(
      write("flat.obj", "mtllib lamp.mtl\nusemtl lamp\nv 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n"));
  EXPECT_TRUE(flat.nothing_to_bake);
  EXPECT_TRUE(contains(flat.message, "no surface with area")) << flat.message;
}

}  // namespace
}  // namespace penumbra

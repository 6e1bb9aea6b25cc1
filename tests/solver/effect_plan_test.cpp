// The effect plan simulates only what a scene calls for, and says so.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include <fmt/format.h>

#include "solver/plan/effect_plan.h"
#include "tests/solver/test_scenes.h"

namespace penumbra {
namespace {

using testing::load_example;
using testing::settings_for;

TEST(EffectPlan, NoRaysWhereNothingCanOcclude) {
  for (const char* name : {"m1", "m2", "furnace_box"}) {
    const Scene scene = load_example(name);
    EXPECT_FALSE(plan_effects(scene, true).trace_visibility) << name;
    EXPECT_EQ(solve_scene(scene, settings_for("tebw", 0.05)).stats.rays, 0u) << name;
  }
  for (const char* name : {"m3", "cornell", "box_on_floor"}) EXPECT_TRUE(plan_effects(load_example(name), true).trace_visibility) << name;
}

TEST(EffectPlan, NoWeightWhereNoPenumbraCanFall) {
  EXPECT_FALSE(plan_effects(load_example("m1"), true).weight_penumbrae);
  EXPECT_TRUE(plan_effects(load_example("m3"), true).weight_penumbrae);
  EXPECT_FALSE(plan_effects(load_example("m3"), false).weight_penumbrae);
}

TEST(EffectPlan, OneChannelForAGreyScene) {
  EXPECT_EQ(plan_effects(load_example("m3"), true).channels, 1);
  EXPECT_EQ(plan_effects(load_example("cornell"), true).channels, 3);
  // One channel solved and copied: the grey result equals the RGB solve of the same scene.
  Scene grey = load_example("cube_top_emitter");
  const Solution one = solve_scene(grey, settings_for("ceb", 0.02));
  grey.materials.front().reflectance.b = std::nextafter(grey.materials.front().reflectance.b, 0.0);
  const Solution three = solve_scene(grey, settings_for("ceb", 0.02));
  ASSERT_EQ(one.leaves.size(), three.leaves.size());
  for (std::size_t i = 0; i < one.leaves.size(); ++i) {
    EXPECT_EQ(one.leaves[i].radiosity.r, one.leaves[i].radiosity.b);
    EXPECT_NEAR(one.leaves[i].radiosity.r, three.leaves[i].radiosity.r, 1e-6 * one.leaves[i].radiosity.r + 1e-12);
  }
}

TEST(EffectPlan, EachDecisionIsSaid) {
  const EffectPlan plan = plan_effects(load_example("m1"), true);
  ASSERT_EQ(plan.notes.size(), 4u);
  EXPECT_NE(plan.notes[0].find("not traced"), std::string::npos);
  EXPECT_NE(plan.notes[1].find("off"), std::string::npos);
  EXPECT_NE(plan.notes[2].find("open"), std::string::npos);
  EXPECT_NE(plan.notes[3].find("channels: 1"), std::string::npos);
}

TEST(EffectPlan, ClosedOnlyWhenEveryEdgeJoinsTwoFaces) {
  EXPECT_TRUE(plan_effects(load_example("furnace_box"), true).closed_environment);
  EXPECT_TRUE(plan_effects(load_example("cube_top_emitter"), true).closed_environment);
  for (const char* open : {"m1", "m2", "m3", "cornell", "box_on_floor"})
    EXPECT_FALSE(plan_effects(load_example(open), true).closed_environment) << open;
}

// An OBJ of triangles, the first one a lamp, loaded as any scene is.
Scene scene_of(const std::vector<std::array<Vec3, 3>>& triangles, const std::string& name) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / fmt::format("penumbra_effect_plan_test_{}_{}", ::getpid(), name);
  fs::create_directories(dir);
  std::ofstream(dir / "scene.mtl") << "newmtl lamp\nKd 0 0 0\nKe 1 1 1\nnewmtl white\nKd 0.5 0.5 0.5\n";
  std::ostringstream obj;
  obj << "mtllib scene.mtl\nusemtl lamp\n";
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    for (const Vec3& v : triangles[t]) obj << fmt::format("v {:.17g} {:.17g} {:.17g}\n", v.x, v.y, v.z);
    if (t == 1) obj << "usemtl white\n";
    obj << fmt::format("f {} {} {}\n", 3 * t + 1, 3 * t + 2, 3 * t + 3);
  }
  std::ofstream(dir / "scene.obj") << obj.str();
  Scene scene = load_obj(dir / "scene.obj");
  fs::remove_all(dir);
  return scene;
}

// The unit cube's six faces, n x n squares each as two triangles facing in, each vertex put where
// `place` says (turned, moved, dented).
std::vector<std::array<Vec3, 3>> closed_box(int n, const std::function<Vec3(const Vec3&)>& place) {
  std::vector<std::array<Vec3, 3>> triangles;
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int b = (axis + 1) % 3, c = (axis + 2) % 3;
      const auto at = [&](int i, int j) {
        Vec3 p(0.0);
        p[axis] = side;
        p[b] = double(i) / n;
        p[c] = double(j) / n;
        return place(p);
      };
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          // e_b x e_c = e_axis: counter-clockwise about it faces the side at 0 inward, the side at 1 out.
          std::array<Vec3, 4> q{at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)};
          if (side == 1) std::swap(q[1], q[3]);
          triangles.push_back({q[0], q[1], q[2]});
          triangles.push_back({q[0], q[2], q[3]});
        }
    }
  return triangles;
}

// What the plan must answer, by testing every patch's plane against every corner.
bool brute_force_inside_convex_hull(const Scene& scene) {
  for (const Patch& p : scene.patches)
    for (const Patch& q : scene.patches)
      for (int i = 0; i < q.corner_count; ++i)
        if (glm::dot(q.corners[i] - p.corners[0], p.normal) < -1e-9 * scene.size()) return false;
  return true;
}

Vec3 rotated(const Vec3& p) {
  const double a = 0.3, b = 1.1;  // about z, then about x
  const Vec3 z(std::cos(a) * p.x - std::sin(a) * p.y, std::sin(a) * p.x + std::cos(a) * p.y, p.z);
  return {z.x, std::cos(b) * z.y - std::sin(b) * z.z, std::sin(b) * z.y + std::cos(b) * z.z};
}

// Scenes where testing every patch against every corner would take 1e9 tests and more.
TEST(EffectPlan, ConvexHullTestOnLargeScenes) {
  // A closed box tessellated into 19,200 triangles, as it stands and turned (normals differing in their
  // last bits), and far from the origin: nothing can occlude.
  const auto identity = [](const Vec3& p) { return p; };
  EXPECT_FALSE(plan_effects(scene_of(closed_box(40, identity), "box"), true).trace_visibility);
  EXPECT_FALSE(plan_effects(scene_of(closed_box(40, rotated), "turned"), true).trace_visibility);
  const auto far = [](const Vec3& p) { return rotated(p) + Vec3(1e4, -3e3, 2e3); };
  EXPECT_FALSE(plan_effects(scene_of(closed_box(40, far), "far"), true).trace_visibility);
  // The same box furnished with 3,600 small cubes standing on its floor (18,000 outward faces more).
  std::vector<std::array<Vec3, 3>> furnished = closed_box(40, identity);
  for (int i = 0; i < 60; ++i)
    for (int j = 0; j < 60; ++j) {
      const Vec3 lo(0.1 + i * 0.013, 0.1 + j * 0.013, 0);
      const auto cube = closed_box(1, [&](const Vec3& p) { return lo + 0.006 * Vec3(p.x, p.y, p.z); });
      // Its faces turned outward, its bottom (axis 2, side 0: triangles 8 and 9) dropped.
      for (std::size_t t = 0; t < cube.size(); ++t)
        if (t != 8 && t != 9) furnished.push_back({cube[t][0], cube[t][2], cube[t][1]});
    }
  EXPECT_TRUE(plan_effects(scene_of(furnished, "furnished"), true).trace_visibility);
}

TEST(EffectPlan, ConvexHullTestIsExactNearItsTolerance) {
  // One vertex of the floor of a box raised or sunk by amounts about the tolerance (1e-9 of the
  // scene's size, sqrt(3)): the answer is the brute force's whichever way it falls.
  for (double dent : {1e-3, -1e-3, 1e-7, -1e-7, 2e-9, -2e-9, 1.7e-9, -1.7e-9, 1.75e-9, -1.75e-9, 1e-10, -1e-10}) {
    const auto dented = [&](const Vec3& p) {
      return p == Vec3(0.5, 0.5, 0) ? Vec3(0.5, 0.5, dent) : p;
    };
    const Scene scene = scene_of(closed_box(6, dented), "dented");
    const bool traced = plan_effects(scene, true).trace_visibility;
    EXPECT_EQ(traced, !brute_force_inside_convex_hull(scene)) << dent;
    // A bump or a pit a thousandth of the box deep can occlude; one far below the tolerance cannot.
    if (std::abs(dent) == 1e-3) {
      EXPECT_TRUE(traced) << dent;
    }
    if (std::abs(dent) == 1e-10) {
      EXPECT_FALSE(traced) << dent;
    }
  }
}

}  // namespace
}  // namespace penumbra

// Degenerate geometry and extreme emitters, built in code: the solver must stay finite and
// non-negative, conserve energy, and match exact form factors where the scene allows an exact answer.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "solver/reconstruction/reconstruction.h"
#include "tests/stability/stability_support.h"

namespace penumbra::stability {
namespace {

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// Everything that breaks careless meshing and visibility at once, over a lit floor: a zero-area
// triangle, a sliver (aspect 1e4), a duplicate face, a coplanar overlapping face, two back-to-back
// faces in one plane, three faces on one edge and a concave polygon.
TEST(DegenerateGeometry, StaysFiniteAndNonNegative) {
  SceneBuilder b;
  const int grey = b.material("grey", Rgb(0.5));
  const int lamp = b.material("lamp", Rgb(0.0), Rgb(1.0));
  const int floor = b.object("floor");
  b.horizontal_rectangle(-1, 1, -1, 1, 0, true, grey, floor);
  b.horizontal_rectangle(-1, 1, -1, 1, 0, true, grey, b.object("duplicate_floor"));
  b.horizontal_rectangle(-0.5, 0.5, -0.5, 0.5, 0, true, grey, b.object("overlapping_floor"));
  const int panel = b.object("back_to_back_panel");
  b.horizontal_rectangle(0.2, 0.6, 0.2, 0.6, 0.8, true, grey, panel);
  b.horizontal_rectangle(0.2, 0.6, 0.2, 0.6, 0.8, false, grey, panel);
  const int fins = b.object("non_manifold_fins");
  const Vec3 foot(-0.6, 0, -0.6), head(-0.6, 0.5, -0.6);
  b.polygon({foot, head, head + Vec3(0.3, 0, 0), foot + Vec3(0.3, 0, 0)}, grey, fins);
  b.polygon({foot, foot + Vec3(0, 0, 0.3), head + Vec3(0, 0, 0.3), head}, grey, fins);
  b.polygon({foot, foot + Vec3(-0.2, 0, -0.2), head + Vec3(-0.2, 0, -0.2), head}, grey, fins);
  b.polygon({{0.8, 0, -0.5}, {0.8, 0, 0.5}, {0.8, 1e-4, 0}}, grey, b.object("sliver"));
  b.polygon({{0.8, 1e-4, 0}, {0.8, 0, 0.5}, {0.8, 0, -0.5}}, grey, b.object("sliver_back"));
  b.polygon({{0, 0.3, 0}, {0, 0.3, 0.5}, {0, 0.3, 1}}, grey, b.object("zero_area"));
  b.polygon({{-0.9, 0.2, 0.3}, {-0.9, 0.6, 0.3}, {-0.9, 0.6, 0.9}, {-0.9, 0.5, 0.9}, {-0.9, 0.5, 0.5},
             {-0.9, 0.2, 0.5}},
            grey, b.object("concave"));
  b.horizontal_rectangle(-0.3, 0.3, -0.3, 0.3, 1.5, false, lamp, b.object("light"));
  const Scene scene = b.finish();
  ASSERT_TRUE(std::any_of(scene.warnings.begin(), scene.warnings.end(),
                          [](const std::string& w) { return contains(w, "zero area") || contains(w, "distinct"); }))
      << "the zero-area triangle was not reported";

  SolverSettings settings;
  settings.eps = 0.05;
  const Solution s = solve_scene(scene, settings);
  expect_finite_and_non_negative(s);
  for (const Leaf& leaf : s.leaves) {
    if (scene.material_of(scene.patches[leaf.patch]).is_emitter()) {
      EXPECT_GE(leaf.radiosity.r, 1.0);
    }
  }
}

// An open scene inside its own convex hull (nothing occludes), with a concave floor, a sliver and a
// zero-area face. Power balance of the whole scene: what is emitted is absorbed or escapes.
//   emitted   sum_i E_i A_i
//   absorbed  sum_i (1 - rho_i) H_i A_i, with the irradiance H_i = (B_i - E_i) / rho_i (rho_i > 0)
//   escaping  sum_i B_i A_i (1 - sum_j F_ij), F_ij the exact leaf-mean form factor to patch j
// The escaping fraction is computed independently of the solver's form factors; it holds exactly only
// in the limit of small leaves, hence a tolerance of a few per cent of the emitted power.
TEST(DegenerateGeometry, OpenSceneConservesEnergy) {
  SceneBuilder b;
  const int floor_material = b.material("floor", Rgb(0.5));
  const int wall_material = b.material("wall", Rgb(0.7));
  const int lamp = b.material("lamp", Rgb(0.3), Rgb(1.0));
  b.polygon({{0, 0, 0}, {0, 0, 2}, {1, 0, 2}, {1, 0, 1}, {2, 0, 1}, {2, 0, 0}}, floor_material, b.object("floor"));
  b.polygon({{0, 0, 0}, {0, 1, 0}, {0, 1, 2}, {0, 0, 2}}, wall_material, b.object("wall_x0"));
  b.polygon({{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {0, 1, 0}}, wall_material, b.object("wall_z0"));
  b.polygon({{0, 1, 2}, {0, 1, 0}, {0, 1.0002, 1}}, wall_material, b.object("sliver"));
  b.polygon({{0, 0.5, 0}, {0, 0.5, 1}, {0, 0.5, 2}}, wall_material, b.object("zero_area"));
  b.horizontal_rectangle(0.25, 0.75, 0.25, 0.75, 1.5, false, lamp, b.object("light"));
  const Scene scene = b.finish();

  // CEB: its estimate is the kernel's mean; TEB's middle value runs high where surfaces touch (the
  // floor and walls here; docs/results.md measures it), which would be counted as energy made.
  SolverSettings settings;
  settings.oracle = "ceb";
  settings.eps = 0.01;
  EffectPlan plan;
  const Solution s = solve_scene(scene, settings, nullptr, &plan);
  expect_finite_and_non_negative(s);
  ASSERT_FALSE(plan.trace_visibility) << "the scene was built to lie inside its convex hull";

  double emitted = 0, absorbed = 0, escaping = 0;
  for (const Leaf& leaf : s.leaves) {
    const Patch& patch = scene.patches[leaf.patch];
    const Material& m = scene.material_of(patch);
    const double rho = m.reflectance.r, e = m.emission.r, radiosity = leaf.radiosity.r;
    emitted += e * leaf.area;
    absorbed += (1 - rho) * (radiosity - e) / rho * leaf.area;
    double reaching_surfaces = 0;
    for (const Patch& target : scene.patches)
      if (&target != &patch) reaching_surfaces += leaf_mean_form_factor(leaf, patch.normal, corners_of(target), 4);
    escaping += radiosity * leaf.area * (1 - reaching_surfaces);
  }
  EXPECT_NEAR((absorbed + escaping) / emitted, 1, 0.03)
      << "emitted " << emitted << ", absorbed " << absorbed << ", escaping " << escaping;
}

// A tiny, very bright emitter (area 1e-6, Ke A = 1) over a floor: the floor leaf under it carries
// Kd Ke times the exact mean form factor over that leaf.
TEST(Emitters, TinyBrightEmitterMatchesExactFormFactor) {
  SceneBuilder b;
  const int floor = b.object("floor");
  b.horizontal_rectangle(-0.5, 0.5, -0.5, 0.5, 0, true, b.material("floor", Rgb(0.5)), floor);
  constexpr double half_side = 0.5e-3;
  b.horizontal_rectangle(-half_side, half_side, -half_side, half_side, 1, false,
                         b.material("lamp", Rgb(0.0), Rgb(1e6)), b.object("light"));
  const Scene scene = b.finish();
  const Solution s = solve_scene(scene, SolverSettings{});
  expect_finite_and_non_negative(s);
  const std::vector<Vec3> light = corners_of(scene.patches.back());
  const Vec3 centre(0, 0, 0);
  const Leaf* under = nullptr;
  for (const Leaf& leaf : s.leaves) {
    if (scene.patches[leaf.patch].object != floor) continue;
    const Vec3 lo = glm::min(glm::min(leaf.corners[0], leaf.corners[1]), leaf.corners[2]);
    const Vec3 hi = glm::max(glm::max(leaf.corners[0], leaf.corners[1]), leaf.corners[2]);
    if (lo.x <= centre.x && centre.x <= hi.x && lo.z <= centre.z && centre.z <= hi.z) under = &leaf;
  }
  ASSERT_NE(under, nullptr);
  const double exact = 0.5 * 1e6 * leaf_mean_form_factor(*under, {0, 1, 0}, light, 16);
  EXPECT_NEAR(under->radiosity.r / exact, 1, 0.02) << "exact " << exact << ", got " << under->radiosity.r;
}

// A unit floor (Kd 0.5) under an emitter 128 x 128 a unit above it, optionally inside black walls
// that close the room against the emitter. Sixteen samples spread over the emitter land tens of units
// away, where the kernel is thousands of times below its peak over the floor (and, walled, behind the
// walls). The floor's mean radiosity must still be Kd times its exact mean form factor to what it sees
// of the emitter: all of it, or the room's opening.
void expect_floor_lit_exactly_by_a_huge_emitter(bool walled) {
  SceneBuilder b;
  const int floor = b.object("floor");
  b.horizontal_rectangle(0, 1, 0, 1, 0, true, b.material("floor", Rgb(0.5)), floor);
  if (walled) {
    const int black = b.material("black_wall", Rgb(0.0));
    b.polygon({{0, 0, 0}, {0, 1, 0}, {0, 1, 1}, {0, 0, 1}}, black, b.object("side_x0"));
    b.polygon({{1, 0, 1}, {1, 1, 1}, {1, 1, 0}, {1, 0, 0}}, black, b.object("side_x1"));
    b.polygon({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, black, b.object("side_z0"));
    b.polygon({{0, 1, 1}, {1, 1, 1}, {1, 0, 1}, {0, 0, 1}}, black, b.object("side_z1"));
  }
  b.horizontal_rectangle(-64, 64, -64, 64, 1, false, b.material("lamp", Rgb(0.0), Rgb(1.0)), b.object("light"));
  const Scene scene = b.finish();
  SolverSettings settings;
  settings.eps = 0.05;
  const Solution s = solve_scene(scene, settings);
  expect_finite_and_non_negative(s);
  const std::vector<Vec3> seen =
      walled ? std::vector<Vec3>{{0, 1, 0}, {1, 1, 0}, {1, 1, 1}, {0, 1, 1}} : corners_of(scene.patches.back());
  // What every output shows: the gathered radiosity at 32 x 32 cell centres, against Kd times Lambert's
  // exact form factor from each.
  double exact = 0, got = 0;
  const int floor_patch = 0;
  ASSERT_EQ(scene.patches[floor_patch].object, floor);
  for (int i = 0; i < 32; ++i)
    for (int j = 0; j < 32; ++j) {
      const Vec3 x((i + 0.5) / 32, 0, (j + 0.5) / 32);
      exact += 0.5 * point_to_polygon_form_factor(x, {0, 1, 0}, seen);
      got += s.radiosity_at(floor_patch, x).r;
    }
  EXPECT_NEAR(got / exact, 1, 0.02) << "exact floor mean " << exact / 1024 << ", got " << got / 1024;
}

TEST(Emitters, EmitterFarLargerThanTheReceiverIsResolved) { expect_floor_lit_exactly_by_a_huge_emitter(false); }

TEST(Emitters, EmitterLargerThanTheRoomLightsTheFloorThroughTheOpening) { expect_floor_lit_exactly_by_a_huge_emitter(true); }

// An emitter facing away from everything passes no light: it keeps its own Ke, the rest stays black.
TEST(Emitters, EmitterFacingAwayLightsNothing) {
  SceneBuilder b;
  const int light = b.object("light");
  b.horizontal_rectangle(-1, 1, -1, 1, 0, true, b.material("floor", Rgb(0.5)), b.object("floor"));
  b.polygon({{-0.5, 0, -0.5}, {-0.5, 1, -0.5}, {-0.5, 1, 0.5}, {-0.5, 0, 0.5}}, b.material("wall", Rgb(0.5)),
            b.object("wall"));
  b.horizontal_rectangle(-0.3, 0.3, -0.3, 0.3, 1.5, true, b.material("lamp", Rgb(0.5), Rgb(2.0)), light);
  const Scene scene = b.finish();
  const Solution s = solve_scene(scene, SolverSettings{});
  expect_finite_and_non_negative(s);
  for (const Leaf& leaf : s.leaves)
    EXPECT_EQ(leaf.radiosity, scene.patches[leaf.patch].object == light ? Rgb(2.0) : Rgb(0.0));
  for (std::size_t v = 0; v < s.mesh.positions.size(); ++v)
    EXPECT_EQ(s.mesh.radiosity[v], scene.patches[s.mesh.vertex_patch[v]].object == light ? Rgb(2.0) : Rgb(0.0));
}

// A red-only emitter in a coloured room: green and blue light never appear, not even by rounding.
TEST(Emitters, RedEmitterLeavesGreenAndBlueExactlyZero) {
  SceneBuilder b;
  b.horizontal_rectangle(-1, 1, -1, 1, 0, true, b.material("floor", Rgb(0.5, 0.6, 0.7)), b.object("floor"));
  b.polygon({{-1, 0, -1}, {-1, 1, -1}, {-1, 1, 1}, {-1, 0, 1}}, b.material("wall", Rgb(0.8, 0.3, 0.9)), b.object("wall"));
  b.polygon({{0.2, 0, 0.2}, {0.2, 0.4, 0.2}, {0.2, 0.4, -0.2}, {0.2, 0, -0.2}}, b.material("block", Rgb(0.9)),
            b.object("block"));
  b.horizontal_rectangle(-0.3, 0.3, -0.3, 0.3, 1.2, false, b.material("lamp", Rgb(0.2, 0.4, 0.6), Rgb(3, 0, 0)),
                         b.object("light"));
  const Scene scene = b.finish();
  SolverSettings settings;
  settings.eps = 0.05;
  const Solution s = solve_scene(scene, settings);
  expect_finite_and_non_negative(s);
  double red = 0;
  for (const Leaf& leaf : s.leaves) {
    EXPECT_EQ(leaf.radiosity.g, 0.0);
    EXPECT_EQ(leaf.radiosity.b, 0.0);
    red = std::max(red, leaf.radiosity.r);
  }
  for (const Rgb& v : s.mesh.radiosity) {
    EXPECT_EQ(v.g, 0.0);
    EXPECT_EQ(v.b, 0.0);
  }
  EXPECT_GE(red, 3.0);
}

}  // namespace
}  // namespace penumbra::stability

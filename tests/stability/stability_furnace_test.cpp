// Reflectance near one: closed unit cubes whose exact radiosity is known (shared/reference-data.md).
// As rho -> 1 every error in the form factors' sum is amplified by rho/(1-rho) and the solve needs
// many sweeps, so these are the scenes where energy gain or a slow stopping rule shows.
#include <algorithm>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/stability/stability_support.h"

namespace penumbra::stability {
namespace {

// The unit cube [0,1]^3 with every face facing inward, each face its own object: top, bottom, sides.
void add_unit_cube(SceneBuilder& b, double reflectance, double top_emission, double other_emission) {
  const int top_material = b.material("top", Rgb(reflectance), Rgb(top_emission));
  const int other_material = b.material("other", Rgb(reflectance), Rgb(other_emission));
  b.horizontal_rectangle(0, 1, 0, 1, 1, false, top_material, b.object("top"));
  b.horizontal_rectangle(0, 1, 0, 1, 0, true, other_material, b.object("bottom"));
  b.polygon({{0, 0, 0}, {0, 1, 0}, {0, 1, 1}, {0, 0, 1}}, other_material, b.object("side_x0"));
  b.polygon({{1, 0, 1}, {1, 1, 1}, {1, 1, 0}, {1, 0, 0}}, other_material, b.object("side_x1"));
  b.polygon({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, other_material, b.object("side_z0"));
  b.polygon({{0, 1, 1}, {1, 1, 1}, {1, 0, 1}, {0, 0, 1}}, other_material, b.object("side_z1"));
}

Scene unit_cube(double reflectance, double top_emission, double other_emission) {
  SceneBuilder b;
  add_unit_cube(b, reflectance, top_emission, other_emission);
  return b.finish();
}

// Coarse enough for the thousands of sweeps rho = 0.999 needs; the exact answer does not depend on
// the mesh, so a coarse hierarchy must reproduce it too.
SolverSettings furnace_settings(int max_iterations) {
  SolverSettings s;
  s.eps = 0.05;
  s.min_area = 2e-3;
  s.tol = 1e-5;
  s.max_iterations = max_iterations;
  return s;
}

struct FurnaceCase {
  double reflectance;
  int gauss_seidel_sweeps;  // reference-data.md: Gauss-Seidel sweeps to 1e-6 relative error
};

class ClosedFurnace : public ::testing::TestWithParam<FurnaceCase> {};

// Every face emits 1 and reflects rho: B = 1/(1-rho) exactly on every leaf, within twice the
// reference sweep count (reaching max_iterations leaves converged unset and warns).
TEST_P(ClosedFurnace, EveryLeafIsEmissionOverOneMinusReflectance) {
  const FurnaceCase c = GetParam();
  const Scene scene = unit_cube(c.reflectance, 1, 1);
  const Solution s = solve_scene(scene, furnace_settings(2 * c.gauss_seidel_sweeps));
  expect_finite_and_non_negative(s);
  const double exact = 1 / (1 - c.reflectance);
  EXPECT_LT(s.stats.iterations, 2 * c.gauss_seidel_sweeps) << "the solve did not meet --tol within the bound";
  double worst = 0;
  for (const Leaf& leaf : s.leaves) worst = std::max(worst, std::abs(leaf.radiosity.r / exact - 1));
  EXPECT_LT(worst, 0.01) << "rho " << c.reflectance << ": exact B " << exact << ", the worst leaf is off by "
                         << 100 * worst << "%; mean of top "
                         << s.object_mean_radiosity(object_named(scene, "top")).r;
}

INSTANTIATE_TEST_SUITE_P(NearOne, ClosedFurnace,
                         ::testing::Values(FurnaceCase{0.99, 687}, FurnaceCase{0.999, 6904}),
                         [](const auto& info) { return info.index == 0 ? std::string("rho0_99") : std::string("rho0_999"); });

// The furnace cube with a box standing on its floor, every surface emitting 1 and reflecting 0.5. The
// floor under the box sees only the box's inside: it receives nothing and has B = 1 exactly, and the
// final gather reads 1 at points under the box. Every point any surface sees has B = 1/(1-0.5) = 2,
// up to the form factors' sampling error (11% at the room's corners at these coarse settings; the
// box's open bottom leaves the scene unclosed, so no rescale makes it exact). A floor leaf across the
// box's outline reads its uncovered part's radiosity within the same sampling error as any other leaf
// (12.5%: such leaves are ten times the minimum area); without the weighting by uncovered share it
// reads the mean over its whole area, buried part included (22% low).
TEST(FurnaceWithABoxOnItsFloor, TheFloorUnderTheBoxReceivesNothing) {
  SceneBuilder b;
  add_unit_cube(b, 0.5, 1, 1);
  const int furnace = b.material("furnace", Rgb(0.5), Rgb(1.0));
  const int box = b.object("box");  // [0.3, 0.7] x [0, 0.4] x [0.3, 0.7], faces outward, no bottom
  b.horizontal_rectangle(0.3, 0.7, 0.3, 0.7, 0.4, true, furnace, box);
  b.polygon({{0.3, 0, 0.3}, {0.3, 0, 0.7}, {0.3, 0.4, 0.7}, {0.3, 0.4, 0.3}}, furnace, box);
  b.polygon({{0.7, 0, 0.3}, {0.7, 0.4, 0.3}, {0.7, 0.4, 0.7}, {0.7, 0, 0.7}}, furnace, box);
  b.polygon({{0.3, 0, 0.3}, {0.3, 0.4, 0.3}, {0.7, 0.4, 0.3}, {0.7, 0, 0.3}}, furnace, box);
  b.polygon({{0.3, 0, 0.7}, {0.7, 0, 0.7}, {0.7, 0.4, 0.7}, {0.3, 0.4, 0.7}}, furnace, box);
  const Scene scene = b.finish();
  const Solution s = solve_scene(scene, furnace_settings(2000));
  expect_finite_and_non_negative(s);
  const int floor = object_named(scene, "bottom");
  const auto under_box = [](const Vec3& p) { return p.x > 0.3 && p.x < 0.7 && p.z > 0.3 && p.z < 0.7; };
  double buried_area = 0, worst_buried = 0, worst_uncovered = 0, worst_straddling = 0;
  for (const Leaf& leaf : s.leaves) {
    if (scene.patches[leaf.patch].object == floor &&
        std::all_of(leaf.corners.begin(), leaf.corners.begin() + leaf.corner_count, under_box)) {
      buried_area += leaf.area;
      worst_buried = std::max(worst_buried, std::abs(leaf.radiosity.r - 1));
    } else {
      worst_uncovered = std::max(worst_uncovered, std::abs(leaf.radiosity.r / 2 - 1));
      if (scene.patches[leaf.patch].object == floor &&
          std::any_of(leaf.corners.begin(), leaf.corners.begin() + leaf.corner_count, under_box))
        worst_straddling = std::max(worst_straddling, std::abs(leaf.radiosity.r / 2 - 1));
    }
  }
  EXPECT_GT(buried_area, 0.5 * 0.4 * 0.4) << "the floor under the box is not refined";
  EXPECT_LT(worst_buried, 1e-9) << "a floor leaf under the box receives light";
  EXPECT_LT(worst_uncovered, 0.15);
  EXPECT_LT(worst_straddling, 0.15) << "a floor leaf across the box's outline reads its whole area's mean";
  int floor_patch = 0;
  while (scene.patches[floor_patch].object != floor) ++floor_patch;
  for (const Vec3& x : {Vec3(0.5, 0, 0.5), Vec3(0.31, 0, 0.5), Vec3(0.5, 0, 0.69)})
    EXPECT_NEAR(s.radiosity_at(floor_patch, x).r, 1.0, 1e-9) << "under the box at " << x.x << ", " << x.z;
  for (const Vec3& x : {Vec3(0.29, 0, 0.5), Vec3(0.1, 0, 0.9)})
    EXPECT_NEAR(s.radiosity_at(floor_patch, x).r, 2.0, 0.2) << "beside the box at " << x.x << ", " << x.z;
}

// Only the top emits (E = 1), every face reflects 0.99. reference-data.md's values solve the six-patch
// system (one radiosity per face, exact patch-to-patch form factors), not face means of the continuous
// solution (which differ by several percent: B varies over each face), so no element may split here
// (min_area above a face's area) and 1024 samples per link make the six-patch form factors near exact.
TEST(CubeTopEmitter, ReflectanceNinetyNineHundredthsMatchesExactValues) {
  const Scene scene = unit_cube(0.99, 1, 0);
  SolverSettings settings = furnace_settings(2 * 687);
  settings.min_area = 2;
  settings.samples = 1024;
  const Solution s = solve_scene(scene, settings);
  ASSERT_EQ(s.leaves.size(), 6u);
  expect_finite_and_non_negative(s);
  EXPECT_LT(s.stats.iterations, 2 * 687);
  const std::vector<std::pair<std::string, double>> exact = {
      {"top", 17.36227},     {"bottom", 16.52743},  {"side_x0", 16.52758},
      {"side_x1", 16.52758}, {"side_z0", 16.52758}, {"side_z1", 16.52758}};
  for (const auto& [name, value] : exact) {
    const double got = s.object_mean_radiosity(object_named(scene, name)).r;
    EXPECT_NEAR(got / value, 1, 0.01) << name << ": exact " << value << ", got " << got;
  }
}

}  // namespace
}  // namespace penumbra::stability

// The final gather against exact answers: M3's floor against the exact direct light (Lambert's
// formula over the unoccluded part of the emitter, study/exact_reference, itself checked against
// brute force), and M1/M2 against their closed-form form factors, at the defaults.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "solver/refinement/form_factor.h"
#include "study/exact_reference.h"
#include "study/receiver_grid.h"
#include "tests/solver/test_scenes.h"

namespace penumbra {
namespace {

using testing::load_example;
using testing::object_index;

// RMS over M3's 64 x 64 floor grid of the error against the exact radiosity, relative to its maximum.
double m3_floor_rms(const Solution& s, const Scene& scene) {
  const ReceiverGrid grid = make_receiver_grid(scene, "floor", 64);
  const auto setup = exact_direct_setup(scene, object_index(scene, "floor"));
  EXPECT_TRUE(setup && setup->exact_radiosity);
  const Rgb kd = scene.materials[scene.patches[setup->receiver_patches[0]].material].reflectance;
  double sum = 0, peak = 0;
  int count = 0;
  for (std::size_t k = 0; k < grid.points.size(); ++k) {
    if (grid.patch[k] < 0) continue;
    const double exact = exact_direct_radiosity(*setup, grid.points[k], grid.normal, kd).r;
    const double got = s.radiosity_at(grid.patch[k], grid.points[k]).r;
    EXPECT_TRUE(std::isfinite(got));
    sum += (got - exact) * (got - exact);
    peak = std::max(peak, exact);
    ++count;
  }
  return std::sqrt(sum / count) / peak;
}

TEST(FinalGather, M3FloorIsCloserToTheExactAnswerThanTheSmoothReconstruction) {
  const Scene scene = load_example("m3");
  SolverSettings gathered;
  SolverSettings smooth;
  smooth.reconstruction = Reconstruction::smooth;
  const Solution g = solve_scene(scene, gathered);
  const Solution s = solve_scene(scene, smooth);
  const double gather_rms = m3_floor_rms(g, scene), smooth_rms = m3_floor_rms(s, scene);
  std::printf("M3 floor, RMS against the exact answer over its peak: gathered %.5f, smooth %.5f\n", gather_rms, smooth_rms);
  EXPECT_LT(gather_rms, 0.5 * smooth_rms) << "gather " << gather_rms << ", smooth " << smooth_rms;
  EXPECT_LT(gather_rms, 0.005);
  EXPECT_GT(g.gather_rays(), 0u);  // shadow rays from the points, toward the light
}

// Mean over an n x n grid of cell centres of one quad patch, through the point evaluation outputs use.
double gathered_patch_mean(const Solution& s, int patch, int n) {
  const Patch& p = s.scene->patches[patch];
  double sum = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double u = (i + 0.5) / n, v = (j + 0.5) / n;
      const Vec3 x = (1 - u) * (1 - v) * p.corners[0] + u * (1 - v) * p.corners[1] + u * v * p.corners[2] + (1 - u) * v * p.corners[3];
      sum += s.radiosity_at(patch, x).r;
    }
  return sum / (n * n);
}

struct Exact {
  const char* scene;
  const char* receiver;
  double form_factor;  // shared/reference-data.md
};

// With the source emitting Ke = 1, the receiver's radiosity is Kd (0.5) times its form factor: at the
// defaults, the solve's leaf mean and the gathered mean are both within 0.5% of the exact value.
TEST(FinalGather, M1AndM2AtTheDefaultsWithinHalfAPercentOfTheExactFormFactor) {
  for (const Exact& e : {Exact{"m1", "receiver", 0.199824895698}, Exact{"m2", "floor", 0.200043776075}}) {
    SCOPED_TRACE(e.scene);
    const Scene scene = load_example(e.scene);
    const Solution s = solve_scene(scene, SolverSettings{});
    const int receiver = object_index(scene, e.receiver);
    EXPECT_NEAR(s.object_mean_radiosity(receiver).r / 0.5, e.form_factor, 0.005 * e.form_factor);
    int patch = 0;
    while (scene.patches[patch].object != receiver) ++patch;
    EXPECT_NEAR(gathered_patch_mean(s, patch, 48) / 0.5, e.form_factor, 0.005 * e.form_factor);
  }
}

// A black box standing on a grey floor, a light above and beside it: floor points just outside the box's
// face toward the light see all of it, though the floor's smallest elements there lie mostly under the
// box, where every sample of their link to the light is blocked. The gather must still find the light.
TEST(FinalGather, FloorJustBesideABoxStandingOnItSeesTheLight) {
  Scene scene;
  const int grey = scene.add_material(Material{"grey", Rgb(0.5), Rgb(0.0), 0});
  const int black = scene.add_material(Material{"black", Rgb(0.0), Rgb(0.0), 0});
  const int lamp = scene.add_material(Material{"lamp", Rgb(0.0), Rgb(1.0), 0});
  const double face = 0.0155;  // the box's face toward the light, off the floor's dyadic split lines
  scene.add_polygon({{-1, 0, -1}, {-1, 0, 1}, {1, 0, 1}, {1, 0, -1}}, grey, scene.add_object("floor"));
  const int box = scene.add_object("box");
  scene.add_polygon({{face, 0, -0.5}, {face, 0.3, -0.5}, {face, 0.3, 0.5}, {face, 0, 0.5}}, black, box);
  scene.add_polygon({{-0.6, 0.3, -0.5}, {-0.6, 0.3, 0.5}, {face, 0.3, 0.5}, {face, 0.3, -0.5}}, black, box);
  scene.add_polygon({{0.4, 1, -0.25}, {0.9, 1, -0.25}, {0.9, 1, 0.25}, {0.4, 1, 0.25}}, lamp, scene.add_object("light"));
  scene.update_bounds();
  const auto setup = exact_direct_setup(scene, object_index(scene, "floor"));
  ASSERT_TRUE(setup && setup->exact_radiosity);
  const Solution s = solve_scene(scene, SolverSettings{});
  double worst = 0;
  for (int k = 0; k <= 180; ++k) {
    const Vec3 x(face + 1e-4, 0, -0.45 + 0.9 * k / 180.0);
    const double exact = exact_direct_radiosity(*setup, x, Vec3(0, 1, 0), Rgb(0.5)).r;
    ASSERT_GT(exact, 0);
    worst = std::max(worst, std::abs(s.radiosity_at(0, x).r / exact - 1));
  }
  EXPECT_LT(worst, 0.01);
}

// A lamp standing above a grey floor, facing +x, its plane off the floor's dyadic split lines: the floor
// behind that plane sees only the lamp's back and gets nothing, though the leaves that straddle it
// link to the lamp; in front, the gathered light is Kd times Lambert's form factor (no other surface
// adds light there). Lambert's formula alone counts the back as the front.
TEST(FinalGather, FloorBehindALampsPlaneGetsNothingFromIt) {
  Scene scene;
  const int grey = scene.add_material(Material{"grey", Rgb(0.5), Rgb(0.0), 0});
  const int lamp = scene.add_material(Material{"lamp", Rgb(0.0), Rgb(1.0), 0});
  scene.add_polygon({{-1, 0, -1}, {-1, 0, 1}, {1, 0, 1}, {1, 0, -1}}, grey, scene.add_object("floor"));
  const double plane = 0.0173;
  const std::vector<Vec3> lamp_polygon = {{plane, 0.2, -0.2}, {plane, 0.6, -0.2}, {plane, 0.6, 0.2}, {plane, 0.2, 0.2}};
  scene.add_polygon(lamp_polygon, lamp, scene.add_object("lamp"));
  scene.update_bounds();
  ASSERT_GT(glm::dot(scene.patches[1].normal, Vec3(1, 0, 0)), 0.99) << "the lamp faces +x";
  const Solution s = solve_scene(scene, SolverSettings{});
  for (int k = 0; k < 20; ++k) {
    const double z = -0.9 + 1.8 * k / 19.0;
    for (double x : {-0.9, -0.5, -0.1, plane - 0.002}) EXPECT_EQ(s.radiosity_at(0, Vec3(x, 0, z)).r, 0.0) << "behind, at " << x << ", " << z;
    for (double x : {plane + 0.002, 0.1, 0.5, 0.9}) {
      const double exact = 0.5 * point_to_polygon_form_factor(Vec3(x, 0, z), Vec3(0, 1, 0), lamp_polygon);
      EXPECT_NEAR(s.radiosity_at(0, Vec3(x, 0, z)).r / exact, 1.0, 0.005) << "in front, at " << x << ", " << z;
    }
  }
}

// A grey square facing +x, and a lamp far wider than it in the plane z = 2 facing it, all but a sliver
// 0.3 wide of which lies behind the square's plane: the square sees only that sliver (F about 0.004,
// under Feps), and the lamp's samples mostly land behind. Refinement must not drop the link for it, as
// it dropped the Cornell box's back wall from the tall block's side facing the red wall (where the
// wall's sliver was most of the side's green and blue light).
TEST(FinalGather, ReceiverSeesTheSliverOfALampMostlyBehindItsPlane) {
  Scene scene;
  const int grey = scene.add_material(Material{"grey", Rgb(0.5), Rgb(0.0), 0});
  const int lamp = scene.add_material(Material{"lamp", Rgb(0.0), Rgb(1.0), 0});
  scene.add_polygon({{0, 0, 0}, {0, 1, 0}, {0, 1, 1}, {0, 0, 1}}, grey, scene.add_object("square"));
  scene.add_polygon({{-20, 0, 2}, {-20, 1, 2}, {0.3, 1, 2}, {0.3, 0, 2}}, lamp, scene.add_object("lamp"));
  scene.update_bounds();
  ASSERT_GT(glm::dot(scene.patches[0].normal, Vec3(1, 0, 0)), 0.99) << "the square faces +x";
  ASSERT_GT(glm::dot(scene.patches[1].normal, Vec3(0, 0, -1)), 0.99) << "the lamp faces -z";
  const std::vector<Vec3> sliver = {{0, 0, 2}, {0.3, 0, 2}, {0.3, 1, 2}, {0, 1, 2}};
  const Solution s = solve_scene(scene, SolverSettings{});
  for (double y : {0.1, 0.5, 0.9})
    for (double z : {0.1, 0.5, 0.9}) {
      const Vec3 x(0, y, z);
      const double exact = 0.5 * point_to_polygon_form_factor(x + Vec3(1e-9, 0, 0), Vec3(1, 0, 0), sliver);
      ASSERT_GT(exact, 0);
      EXPECT_NEAR(s.radiosity_at(0, x).r / exact, 1.0, 0.01) << "at " << y << ", " << z;
    }
}

}  // namespace
}  // namespace penumbra

// Closed environments with exact answers (shared/reference-data.md): a box whose every face emits E
// and reflects rho has B = E / (1 - rho) everywhere; the unit cube lit by its top alone has exact
// values from the exact form factors. The stopping rule must get there for rho near one.
#include <gtest/gtest.h>

#include <cstdint>
#include <memory>

#include "solver/hierarchy/element_tree.h"
#include "solver/plan/effect_plan.h"
#include "solver/refinement/refinement.h"
#include "solver/solve/radiosity_solve.h"
#include "tests/solver/test_scenes.h"

namespace penumbra {
namespace {

using testing::load_example;
using testing::mean_radiosity;
using testing::settings_for;

void set_reflectance(Scene& scene, double rho) {
  for (Material& m : scene.materials) m.reflectance = Rgb(rho);
}

TEST(Furnace, EveryFaceEmittingGivesEOverOneMinusRho) {
  for (double rho : {0.5, 0.9}) {
    Scene scene = load_example("furnace_box");
    set_reflectance(scene, rho);
    const Solution s = solve_scene(scene, settings_for("tebw", 0.01));
    for (const Leaf& leaf : s.leaves) ASSERT_NEAR(leaf.radiosity.r, 1 / (1 - rho), 0.01 / (1 - rho)) << "rho " << rho;
  }
}

struct CubeCase {
  double rho, top, bottom, side;
};

class CubeLitFromTop : public ::testing::TestWithParam<CubeCase> {};

// The reference values solve the six-patch system (one radiosity per face), so no element may split
// here (min_area above a face's area); 1024 samples per link make the estimates near exact.
TEST_P(CubeLitFromTop, MatchesExactValues) {
  const CubeCase& c = GetParam();
  Scene scene = load_example("cube_top_emitter");
  set_reflectance(scene, c.rho);
  SolverSettings settings = settings_for("ceb", 0.005);
  settings.min_area = 2;
  settings.samples = 1024;
  const Solution s = solve_scene(scene, settings);
  ASSERT_EQ(s.leaves.size(), 6u);
  EXPECT_NEAR(mean_radiosity(s, "top"), c.top, 0.01 * c.top);
  EXPECT_NEAR(mean_radiosity(s, "bottom"), c.bottom, 0.01 * c.bottom);
  for (const char* side : {"side_x0", "side_x1", "side_z0", "side_z1"})
    EXPECT_NEAR(mean_radiosity(s, side), c.side, 0.01 * c.side) << side;
}

INSTANTIATE_TEST_SUITE_P(Reference, CubeLitFromTop,
                         ::testing::Values(CubeCase{0.5, 1.0909091, 0.1817458, 0.1818363},
                                           CubeCase{0.9, 2.3728814, 1.5253106, 1.5254520}),
                         [](const auto& info) { return "rho_0" + std::to_string(int(info.param.rho * 100)); });

// The same cube at the defaults, subdivided: against the continuous face means (each face's mean of
// B(x), which the six-patch values above are not) of an independent collocation solve,
// tests/reference/path_tracer_test.py's cube_face_means_by_collocation at 36 x 36 squares a face
// (at 12 and 24 squares it is within 0.12% of these), and against energy conservation, sum of (B - E) over
// the six unit faces = 1 / (1/rho - 1) = 1 for rho = 0.5. Both with the closed scene's rescale of every
// leaf's form factors to 1 and without it, where the form factors as refined decide alone, at seeds 0-3.
constexpr double kCubeTop = 1.10428, kCubeBottom = 0.17125, kCubeSide = 0.18112;

TEST(CubeLitFromTopAtTheDefaults, MatchesTheContinuousFaceMeansWithAndWithoutTheRescale) {
  const Scene scene = load_example("cube_top_emitter");
  for (std::uint64_t seed = 0; seed < 4; ++seed) {
    SolverSettings settings;
    settings.seed = seed;
    const auto oracle = make_refinement_oracle(settings.oracle);
    EffectPlan plan = plan_effects(scene, oracle->weighted());
    ASSERT_TRUE(plan.closed_environment);
    ASSERT_FALSE(plan.trace_visibility);
    Hierarchy hierarchy(scene, settings.seed);
    Refiner refiner(hierarchy, plan, *oracle, settings, nullptr, nullptr);
    const std::vector<double> brightness = {1, 0, 0, 0, 0, 0};
    const std::vector<Link> links = refiner.refine_all(brightness);
    const double continuous[6] = {kCubeTop, kCubeBottom, kCubeSide, kCubeSide, kCubeSide, kCubeSide};
    for (const bool rescaled : {true, false}) {
      plan.closed_environment = rescaled;
      const SolveResult solved = solve_radiosity(hierarchy, links, plan, settings, nullptr);
      // A leaf's form factors are its links' means over their receivers, which sum to 0.8-1.25 a leaf,
      // highest along the lit edges, where the light is too: as refined, the faces stray by up to
      // 1.5% and the energy runs up to 0.7% high (24 Dec, seeds 0-3; at seed 0 alone, 0.6% and 0.03%).
      // Rescaled, every leaf's sum is 1 (faces within 0.7%) at the cost of reciprocity (energy within
      // 0.26%). The outputs gather every link's exact form factor at each point: cube_output_test
      // holds them to 0.5% and 2e-3.
      const double face_bound = rescaled ? 0.01 : 0.02, energy_bound = rescaled ? 5e-3 : 1e-2;
      double reflected = 0;
      for (int p = 0; p < hierarchy.patch_count(); ++p) {
        const double b = solved.radiosity[hierarchy.root(p).index].r;
        reflected += b - scene.material_of(scene.patches[p]).emission.r;
        EXPECT_NEAR(b, continuous[p], face_bound * continuous[p])
            << "face " << p << (rescaled ? ", rescaled" : ", as refined") << ", seed " << seed;
      }
      EXPECT_NEAR(reflected, 1.0, energy_bound) << (rescaled ? "rescaled" : "as refined") << ", seed " << seed;
    }
  }
}

}  // namespace
}  // namespace penumbra

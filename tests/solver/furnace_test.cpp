// Closed environments with exact answers (shared/reference-data.md): a box whose every face emits E
// and reflects rho has B = E / (1 - rho) everywhere; the unit cube lit by its top alone has exact
// values from the exact form factors. The stopping rule must get there for rho near one.
#include <gtest/gtest.h>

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

}  // namespace
}  // namespace penumbra

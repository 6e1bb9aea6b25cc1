// The seed's M1 and M2 against their exact form factors (shared/reference-data.md): with the source
// emitting Ke = 1 and nothing else lit, the receiver's mean radiosity is Kd times its form factor.
#include <gtest/gtest.h>

#include "tests/solver/test_scenes.h"

namespace penumbra {
namespace {

using testing::load_example;
using testing::mean_radiosity;
using testing::settings_for;

constexpr double kParallelSquares = 0.199824895698;       // M1
constexpr double kPerpendicularSquares = 0.200043776075;  // M2

struct Case {
  const char* scene;
  const char* receiver;
  double exact;
  const char* oracle;
  double eps;
};

class ExactFormFactor : public ::testing::TestWithParam<Case> {};

TEST_P(ExactFormFactor, WithinOnePercentAtFineTolerance) {
  const Case& c = GetParam();
  const Scene scene = load_example(c.scene);
  const Solution s = solve_scene(scene, settings_for(c.oracle, c.eps));
  const double kd = 0.5;  // the receivers' Kd in examples/m1 and m2
  EXPECT_NEAR(mean_radiosity(s, c.receiver) / kd, c.exact, 0.01 * c.exact) << c.scene << " " << c.oracle;
}

INSTANTIATE_TEST_SUITE_P(SeedScenes, ExactFormFactor,
                         ::testing::Values(Case{"m1", "receiver", kParallelSquares, "ceb", 1e-3},
                                           Case{"m1", "receiver", kParallelSquares, "teb", 1e-3},
                                           Case{"m1", "receiver", kParallelSquares, "tebw", 1e-3},
                                           Case{"m2", "floor", kPerpendicularSquares, "ceb", 1e-3},
                                           Case{"m2", "floor", kPerpendicularSquares, "teb", 3e-4},
                                           Case{"m2", "floor", kPerpendicularSquares, "bf", 1e-3}),
                         [](const auto& info) {
                           return std::string(info.param.scene) + "_" + info.param.oracle + "_" +
                                  std::to_string(int(info.param.eps * 1e5)) + "e5";
                         });

// Where the squares touch the kernel is unbounded; every estimate must still be finite, and no
// receiver may gather more than all of its hemisphere.
TEST(TouchingPatches, FormFactorsStayBounded) {
  const Scene scene = load_example("m2");
  for (const char* oracle : {"ceb", "teb", "cebw", "tebw", "bf"}) {
    const Solution s = solve_scene(scene, settings_for(oracle, 0.02));
    for (const Leaf& leaf : s.leaves) {
      ASSERT_TRUE(std::isfinite(leaf.radiosity.r));
      // Floor Kd 0.5 under a wall of B = 1: B <= Kd * 1 * (sum of form factors <= 1), plus tolerance.
      if (scene.objects[scene.patches[leaf.patch].object].name == "floor") {
        EXPECT_LE(leaf.radiosity.r, 0.5 * 1.01) << oracle;
      }
    }
  }
}

}  // namespace
}  // namespace penumbra

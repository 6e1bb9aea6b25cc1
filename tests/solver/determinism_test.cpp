// Same input, same bits, whatever the thread count.
#include <gtest/gtest.h>

#include <cstring>

#include "tests/solver/test_scenes.h"

namespace penumbra {
namespace {

std::vector<double> leaf_values(const Solution& s) {
  std::vector<double> v;
  for (const Leaf& l : s.leaves) {
    v.insert(v.end(), {l.radiosity.r, l.radiosity.g, l.radiosity.b, l.area});
    for (int i = 0; i < l.corner_count; ++i) v.insert(v.end(), {l.corners[i].x, l.corners[i].y, l.corners[i].z});
  }
  return v;
}

TEST(Determinism, IdenticalBitsAcrossRunsAndThreadCounts) {
  const Scene scene = testing::load_example("cornell");
  SolverSettings settings = testing::settings_for("tebw", 0.05);
  std::vector<std::vector<double>> runs;
  for (int threads : {1, 2, 2}) {
    settings.threads = threads;
    const Solution s = solve_scene(scene, settings);
    runs.push_back(leaf_values(s));
    EXPECT_GT(s.stats.rays, 0u);
  }
  for (std::size_t i = 1; i < runs.size(); ++i) {
    ASSERT_EQ(runs[0].size(), runs[i].size());
    EXPECT_EQ(std::memcmp(runs[0].data(), runs[i].data(), runs[0].size() * sizeof(double)), 0) << "run " << i;
  }
}

// --seed draws other samples: each seed keeps its bits on one thread and two, seeds differ from each
// other, and every draw stays an estimate of the same answer (M1's receiver, its radiosity over Kd,
// within 0.5% of the exact parallel-squares form factor of reference-data.md).
TEST(Determinism, EverySeedIsItsOwnDrawOfTheSameAnswer) {
  const Scene scene = testing::load_example("m1");
  const int receiver = testing::object_index(scene, "receiver");
  std::vector<double> first_draw;
  for (std::size_t seed : {0, 1, 2, 3}) {
    SolverSettings settings;
    settings.seed = seed;
    settings.threads = 1;
    const Solution one = solve_scene(scene, settings);
    settings.threads = 2;
    const Solution two = solve_scene(scene, settings);
    const std::vector<double> a = leaf_values(one), b = leaf_values(two);
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0) << "seed " << seed;
    if (seed == 0) first_draw = a;
    else EXPECT_TRUE(a.size() != first_draw.size() || std::memcmp(a.data(), first_draw.data(), a.size() * sizeof(double)) != 0) << "seed " << seed;
    EXPECT_NEAR(one.object_mean_radiosity(receiver).r / 0.5, 0.199824895698, 0.005 * 0.199824895698) << "seed " << seed;
  }
}

}  // namespace
}  // namespace penumbra

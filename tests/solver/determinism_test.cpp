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

}  // namespace
}  // namespace penumbra

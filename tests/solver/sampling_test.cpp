// Seeded sampling: the stratified points are a Latin hypercube (one point in every row and column),
// which the kernel estimates rely on.
#include <cstdint>
#include <set>

#include <gtest/gtest.h>

#include "solver/refinement/sampling.h"

namespace penumbra {
namespace {

TEST(Sampling, StratifiedPointsTakeEveryRowAndColumnOnce) {
  for (const int n : {1, 4, 16, 64, 300}) {
    SampleRng rng(static_cast<std::uint64_t>(n));
    const auto points = stratified_unit_square(n, rng);
    ASSERT_EQ(points.size(), static_cast<std::size_t>(n));
    std::set<int> rows, columns;
    for (const auto& [u, v] : points) {
      ASSERT_TRUE(u >= 0 && u < 1 && v >= 0 && v < 1) << u << ", " << v;
      rows.insert(static_cast<int>(u * n));
      columns.insert(static_cast<int>(v * n));
    }
    EXPECT_EQ(rows.size(), static_cast<std::size_t>(n));
    EXPECT_EQ(columns.size(), static_cast<std::size_t>(n));
  }
}

}  // namespace
}  // namespace penumbra

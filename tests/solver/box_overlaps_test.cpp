// The grid search for overlapping boxes finds exactly the pairs that testing every pair finds: boxes
// of mixed sizes (many small ones, a few spanning most of the scene, flat ones, points), touching
// faces included.
#include <gtest/gtest.h>

#include <random>

#include "solver/refinement/box_overlaps.h"

namespace penumbra {
namespace {

std::vector<std::pair<int, int>> every_pair_that_overlaps(const std::vector<Box>& boxes) {
  std::vector<std::pair<int, int>> pairs;
  for (int p = 0; p < static_cast<int>(boxes.size()); ++p)
    for (int q = p + 1; q < static_cast<int>(boxes.size()); ++q) {
      const Box& a = boxes[p];
      const Box& b = boxes[q];
      if (a.lo.x <= b.hi.x && b.lo.x <= a.hi.x && a.lo.y <= b.hi.y && b.lo.y <= a.hi.y && a.lo.z <= b.hi.z && b.lo.z <= a.hi.z)
        pairs.emplace_back(p, q);
    }
  return pairs;
}

TEST(BoxOverlaps, GridFindsTheSamePairsAsTestingEveryPair) {
  std::mt19937_64 random(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<Box> boxes;
    for (int i = 0; i < 400; ++i) {
      const Vec3 corner(10 * unit(random), 10 * unit(random), 10 * unit(random));
      const double kind = unit(random);
      const double side = kind < 0.02 ? 8.0 : kind < 0.5 ? 0.3 : 0.05;  // a few large, many small
      Vec3 size(side * unit(random), side * unit(random), side * unit(random));
      if (kind > 0.9) size.y = 0;      // flat, as an axis-aligned face's box
      if (kind > 0.98) size = Vec3(0.0);  // a point
      boxes.push_back({corner, corner + size});
    }
    // Boxes that only touch: one face of each on the same plane.
    boxes.push_back({Vec3(2, 2, 2), Vec3(3, 3, 3)});
    boxes.push_back({Vec3(3, 2.5, 2.5), Vec3(4, 3.5, 3.5)});
    EXPECT_EQ(overlapping_boxes(boxes), every_pair_that_overlaps(boxes)) << "trial " << trial;
  }
}

TEST(BoxOverlaps, FewerThanTwoBoxesOverlapNothing) {
  EXPECT_TRUE(overlapping_boxes({}).empty());
  EXPECT_TRUE(overlapping_boxes({Box{Vec3(0.0), Vec3(1.0)}}).empty());
}

}  // namespace
}  // namespace penumbra

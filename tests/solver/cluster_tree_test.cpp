// The cluster tree against what it must be whatever its shape: every patch in exactly one leaf,
// every node's box, area and patch range the union of its children's, and the box query equal to
// testing every patch's box.
#include <gtest/gtest.h>

#include <random>

#include "solver/hierarchy/cluster_tree.h"
#include "solver/scene/scene.h"

namespace penumbra {
namespace {

Scene random_triangles(int count, unsigned seed) {
  Scene scene;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> at(-10, 10), offset(-0.5, 0.5);
  scene.materials.resize(1);
  for (int i = 0; i < count; ++i) {
    Patch p;
    const Vec3 base(at(rng), at(rng), at(rng));
    p.corners[0] = base;
    p.corners[1] = base + Vec3(1 + offset(rng), offset(rng), 0);
    p.corners[2] = base + Vec3(offset(rng), 1 + offset(rng), offset(rng));
    p.corner_count = 3;
    p.area = 0.5 * glm::length(glm::cross(p.corners[1] - p.corners[0], p.corners[2] - p.corners[0]));
    p.normal = glm::normalize(glm::cross(p.corners[1] - p.corners[0], p.corners[2] - p.corners[0]));
    scene.patches.push_back(p);
  }
  return scene;
}

bool contains(const Box& outer, const Box& inner) {
  return outer.lo.x <= inner.lo.x && outer.lo.y <= inner.lo.y && outer.lo.z <= inner.lo.z && inner.hi.x <= outer.hi.x &&
         inner.hi.y <= outer.hi.y && inner.hi.z <= outer.hi.z;
}

TEST(ClusterTree, EveryPatchInOneLeafAndNodesHoldTheirChildren) {
  const Scene scene = random_triangles(1000, 7);
  const ClusterTree tree(scene);
  ASSERT_EQ(tree.nodes().size(), 2 * scene.patches.size() - 1);
  std::vector<int> seen(scene.patches.size(), 0);
  for (std::size_t i = 0; i < tree.nodes().size(); ++i) {
    const ClusterNode& n = tree.node(static_cast<int>(i));
    if (n.is_leaf()) {
      ASSERT_EQ(n.count, 1);
      const int patch = tree.patches()[n.first];
      ++seen[patch];
      EXPECT_EQ(tree.leaf_of(patch), static_cast<int>(i));
      EXPECT_TRUE(contains(n.box, patch_box(scene.patches[patch])));
      EXPECT_DOUBLE_EQ(n.area, scene.patches[patch].area);
      continue;
    }
    const ClusterNode& a = tree.node(n.children[0]);
    const ClusterNode& b = tree.node(n.children[1]);
    EXPECT_EQ(a.parent, static_cast<int>(i));
    EXPECT_EQ(b.parent, static_cast<int>(i));
    EXPECT_EQ(a.first, n.first);
    EXPECT_EQ(b.first, n.first + a.count);
    EXPECT_EQ(a.count + b.count, n.count);
    EXPECT_NEAR(a.area + b.area, n.area, 1e-12 * n.area);
    EXPECT_TRUE(contains(n.box, a.box) && contains(n.box, b.box));
    // A median split: the halves differ by at most one patch.
    EXPECT_LE(std::abs(a.count - b.count), 1);
    EXPECT_LE(glm::length(a.box.hi - a.centre), a.radius * (1 + 1e-12));
  }
  for (int count : seen) EXPECT_EQ(count, 1);
}

TEST(ClusterTree, BoxQueryFindsWhatTestingEveryPatchFinds) {
  const Scene scene = random_triangles(2000, 11);
  const ClusterTree tree(scene);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> at(-12, 12), side(0, 6);
  for (int trial = 0; trial < 50; ++trial) {
    const Vec3 lo(at(rng), at(rng), at(rng));
    const Box query{lo, lo + Vec3(side(rng), side(rng), side(rng))};
    std::vector<int> found;
    tree.for_each_patch_in(query, [&](int p) { found.push_back(p); });
    std::sort(found.begin(), found.end());
    std::vector<int> expected;
    for (int p = 0; p < static_cast<int>(scene.patches.size()); ++p)
      if (boxes_overlap(patch_box(scene.patches[p]), query)) expected.push_back(p);
    EXPECT_EQ(found, expected) << "query " << trial;
  }
}

}  // namespace
}  // namespace penumbra

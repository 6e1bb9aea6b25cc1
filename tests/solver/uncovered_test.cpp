// The uncovered share on the Cornell box against its geometry: rays from under a block or from the
// ceiling behind the lamp meet only back faces; elsewhere they meet a front face or leave the box; and
// each leaf's share is the count of its 3 x 3 measuring points that no block footprint or lamp covers,
// counted here from the OBJ's corners alone.
#include <gtest/gtest.h>

#include <vector>

#include "solver/hierarchy/element_tree.h"
#include "solver/refinement/uncovered.h"
#include "solver/refinement/visibility.h"
#include "tests/solver/test_scenes.h"

namespace penumbra {
namespace {

using testing::load_example;
using testing::object_index;

// Whether (x, z) lies inside the polygon's outline projected on the floor (convex, any winding).
bool inside_xz(const Patch& p, double x, double z) {
  int sign = 0;
  for (int i = 0; i < p.corner_count; ++i) {
    const Vec3& a = p.corners[i];
    const Vec3& b = p.corners[(i + 1) % p.corner_count];
    const double cross = (b.x - a.x) * (z - a.z) - (b.z - a.z) * (x - a.x);
    const int s = cross > 0 ? 1 : -1;
    if (sign != 0 && s != sign) return false;
    sign = s;
  }
  return true;
}

// The horizontal patches of the named objects facing the given way (the blocks' tops, the lamp).
std::vector<const Patch*> horizontal_patches(const Scene& scene, const std::vector<std::string>& objects) {
  std::vector<const Patch*> out;
  for (const std::string& name : objects)
    for (const Patch& p : scene.patches)
      if (p.object == object_index(scene, name) && std::abs(p.normal.y) > 0.99) out.push_back(&p);
  return out;
}

TEST(Uncovered, RaysFromUnderABlockAndBehindTheLampMeetOnlyBackFaces) {
  const Scene scene = load_example("cornell");
  const VisibilityOracle visibility(scene);
  const Vec3 up(0, 1, 0), down(0, -1, 0);
  for (const Vec3& d : {Vec3(0, 1, 0), Vec3(0.5, 1, 0.2), Vec3(-0.3, 1, -0.6)}) {
    EXPECT_FALSE(visibility.reaches_front_or_escapes(Vec3(186, 0, 169), up, d)) << "under the short block";
    EXPECT_FALSE(visibility.reaches_front_or_escapes(Vec3(368, 0, 351), up, d)) << "under the tall block";
    EXPECT_TRUE(visibility.reaches_front_or_escapes(Vec3(450, 0, 100), up, d)) << "the open floor";
  }
  EXPECT_FALSE(visibility.reaches_front_or_escapes(Vec3(278, 548.8, 279.5), down, Vec3(0.1, -1, 0.1)))
      << "the ceiling behind the lamp";
  EXPECT_TRUE(visibility.reaches_front_or_escapes(Vec3(100, 548.8, 100), down, Vec3(0.1, -1, 0.1)))
      << "the ceiling away from the lamp";
}

TEST(Uncovered, LeavesCountTheirUncoveredMeasuringPoints) {
  const Scene scene = load_example("cornell");
  const VisibilityOracle visibility(scene);
  Hierarchy hierarchy(scene);
  // The floor and the ceiling split twice, into 16 leaves each: 144 measuring points a patch.
  for (int p = 0; p < hierarchy.patch_count(); ++p) {
    if (scene.patches[p].object != object_index(scene, "floor") && scene.patches[p].object != object_index(scene, "ceiling")) continue;
    hierarchy.root(p).split();
    for (auto& child : hierarchy.root(p).children) child->split();
  }
  EXPECT_GT(measure_uncovered(hierarchy, visibility), 0u);
  const auto block_tops = horizontal_patches(scene, {"short_block", "tall_block"});
  const auto lamp = horizontal_patches(scene, {"light"});
  ASSERT_EQ(block_tops.size(), 2u);
  ASSERT_EQ(lamp.size(), 1u);
  for (const auto& [object, covers] : {std::pair{"floor", block_tops}, std::pair{"ceiling", lamp}}) {
    int covered_points = 0;
    for (int p = 0; p < hierarchy.patch_count(); ++p) {
      if (scene.patches[p].object != object_index(scene, object)) continue;
      for_each_element(hierarchy.root(p), [&](const Element& leaf) {
        if (!leaf.is_leaf()) return;
        int uncovered = 0;
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) {
            const Vec3 x = leaf.point((a + 0.5) / 3, (b + 0.5) / 3);
            bool covered = false;
            for (const Patch* c : covers) covered = covered || inside_xz(*c, x.x, x.z);
            uncovered += !covered;
            covered_points += covered;
          }
        EXPECT_FLOAT_EQ(leaf.uncovered, uncovered / 9.0f) << object << " patch " << p << " leaf " << leaf.key;
      });
    }
    EXPECT_GT(covered_points, 0) << "no measuring point of the " << object << " is covered: the test would prove nothing";
  }
  // The back wall sees the room from every point.
  for (int p = 0; p < hierarchy.patch_count(); ++p) {
    if (scene.patches[p].object == object_index(scene, "back_wall")) {
      EXPECT_EQ(hierarchy.root(p).uncovered, 1.0f);
    }
  }
}

}  // namespace
}  // namespace penumbra

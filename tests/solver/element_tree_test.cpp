// The element tree's lazy split, called from many threads at once.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

#include "solver/hierarchy/element_tree.h"
#include "tests/solver/test_scenes.h"

namespace penumbra {
namespace {

// Every thread asks for the same split at the same moment: the children are made once, and exactly one
// call says it made them (the Refiner counts elements by that answer).
TEST(ElementSplit, ExactlyOneOfManyConcurrentCallsCreatesTheChildren) {
  const Scene scene = testing::load_example("m1");
  for (int round = 0; round < 20; ++round) {
    Hierarchy hierarchy(scene);
    Element& root = hierarchy.root(0);
    std::atomic<bool> go{false};
    std::atomic<int> created{0};
    std::vector<std::thread> threads;
    for (int t = 0; t < 8; ++t)
      threads.emplace_back([&] {
        while (!go.load()) std::this_thread::yield();
        if (root.split()) ++created;
      });
    go = true;
    for (std::thread& t : threads) t.join();
    EXPECT_EQ(created.load(), 1) << "round " << round;
    EXPECT_FALSE(root.is_leaf());
    EXPECT_EQ(hierarchy.element_count(), scene.patches.size() + 4);
    EXPECT_FALSE(root.split()) << "a later call creates nothing";
  }
}

}  // namespace
}  // namespace penumbra

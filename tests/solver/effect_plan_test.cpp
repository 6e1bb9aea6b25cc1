// The effect plan simulates only what a scene calls for, and says so.
#include <gtest/gtest.h>

#include "solver/plan/effect_plan.h"
#include "tests/solver/test_scenes.h"

namespace penumbra {
namespace {

using testing::load_example;
using testing::settings_for;

TEST(EffectPlan, NoRaysWhereNothingCanOcclude) {
  for (const char* name : {"m1", "m2", "furnace_box"}) {
    const Scene scene = load_example(name);
    EXPECT_FALSE(plan_effects(scene, true).trace_visibility) << name;
    EXPECT_EQ(solve_scene(scene, settings_for("tebw", 0.05)).stats.rays, 0u) << name;
  }
  for (const char* name : {"m3", "cornell", "box_on_floor"}) EXPECT_TRUE(plan_effects(load_example(name), true).trace_visibility) << name;
}

TEST(EffectPlan, NoWeightWhereNoPenumbraCanFall) {
  EXPECT_FALSE(plan_effects(load_example("m1"), true).weight_penumbrae);
  EXPECT_TRUE(plan_effects(load_example("m3"), true).weight_penumbrae);
  EXPECT_FALSE(plan_effects(load_example("m3"), false).weight_penumbrae);
}

TEST(EffectPlan, OneChannelForAGreyScene) {
  EXPECT_EQ(plan_effects(load_example("m3"), true).channels, 1);
  EXPECT_EQ(plan_effects(load_example("cornell"), true).channels, 3);
  // One channel solved and copied: the grey result equals the RGB solve of the same scene.
  Scene grey = load_example("cube_top_emitter");
  const Solution one = solve_scene(grey, settings_for("ceb", 0.02));
  grey.materials.front().reflectance.b = std::nextafter(grey.materials.front().reflectance.b, 0.0);
  const Solution three = solve_scene(grey, settings_for("ceb", 0.02));
  ASSERT_EQ(one.leaves.size(), three.leaves.size());
  for (std::size_t i = 0; i < one.leaves.size(); ++i) {
    EXPECT_EQ(one.leaves[i].radiosity.r, one.leaves[i].radiosity.b);
    EXPECT_NEAR(one.leaves[i].radiosity.r, three.leaves[i].radiosity.r, 1e-6 * one.leaves[i].radiosity.r + 1e-12);
  }
}

TEST(EffectPlan, EachDecisionIsSaid) {
  const EffectPlan plan = plan_effects(load_example("m1"), true);
  ASSERT_EQ(plan.notes.size(), 4u);
  EXPECT_NE(plan.notes[0].find("not traced"), std::string::npos);
  EXPECT_NE(plan.notes[1].find("off"), std::string::npos);
  EXPECT_NE(plan.notes[2].find("open"), std::string::npos);
  EXPECT_NE(plan.notes[3].find("channels: 1"), std::string::npos);
}

TEST(EffectPlan, ClosedOnlyWhenEveryEdgeJoinsTwoFaces) {
  EXPECT_TRUE(plan_effects(load_example("furnace_box"), true).closed_environment);
  EXPECT_TRUE(plan_effects(load_example("cube_top_emitter"), true).closed_environment);
  for (const char* open : {"m1", "m2", "m3", "cornell", "box_on_floor"})
    EXPECT_FALSE(plan_effects(load_example(open), true).closed_environment) << open;
}

}  // namespace
}  // namespace penumbra

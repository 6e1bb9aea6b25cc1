// Direct light on the Cornell box's floor against the reference (shared/reference-data.md): with every
// other surface black, the floor's mean radiosity is Kd x Ke x F(floor <- light), and by reciprocity
// F(floor <- light) = (A_light / A_floor) F(light -> floor): 0.2415362002 unoccluded, 0.123153 past the blocks.
#include <gtest/gtest.h>

#include "tests/solver/test_scenes.h"

namespace penumbra {
namespace {

double light_area(const Scene& scene) {
  double area = 0;
  for (const Patch& p : scene.patches)
    if (scene.objects[p.object].name == "light") area += p.area;
  return area;
}

// Only the floor reflects (Kd 0.5), only the light emits (Ke 1); optionally without the blocks.
Scene direct_light_cornell(bool with_blocks) {
  Scene scene = testing::load_example("cornell");
  const int floor = scene.add_material({"floor", Rgb(0.5), Rgb(0.0)});
  const int black = scene.add_material({"black", Rgb(0.0), Rgb(0.0)});
  const int lamp = scene.add_material({"lamp", Rgb(0.0), Rgb(1.0)});
  std::vector<Patch> kept;
  for (Patch p : scene.patches) {
    const std::string& name = scene.objects[p.object].name;
    if (!with_blocks && (name == "short_block" || name == "tall_block")) continue;
    p.material = name == "floor" ? floor : name == "light" ? lamp : black;
    kept.push_back(p);
  }
  scene.patches = kept;
  return scene;
}

TEST(DirectLight, CornellFloorMatchesReference) {
  for (const bool blocks : {false, true}) {
    const Scene scene = direct_light_cornell(blocks);
    for (const char* oracle : {"ceb", "tebw"}) {
      const Solution s = solve_scene(scene, testing::settings_for(oracle, 0.002));
      double floor_area = 0;
      const double mean = s.object_mean_radiosity(testing::object_index(scene, "floor"), &floor_area).r;
      const double exact = 0.5 * light_area(scene) / floor_area * (blocks ? 0.123153 : 0.2415362002);
      EXPECT_NEAR(mean, exact, 0.01 * exact) << oracle << (blocks ? " with the blocks" : " without");
    }
  }
}

}  // namespace
}  // namespace penumbra

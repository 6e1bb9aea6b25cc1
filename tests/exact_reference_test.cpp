// The exact direct light against brute-force Monte Carlo over the source, and the grid error metrics
// against values worked out by hand.
#include "study/exact_reference.h"

#include <array>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "solver/errors.h"
#include "solver/refinement/form_factor.h"
#include "study/error_metrics.h"

namespace penumbra {
namespace {

constexpr double kPi = 3.14159265358979323846;
using Polygon = std::vector<Vec3>;

Polygon rectangle_at_height(double x0, double x1, double y0, double y1, double z) {
  return {{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}};
}

Polygon reversed(const Polygon& polygon) { return Polygon(polygon.rbegin(), polygon.rend()); }

// Scenes are built from Scene's fields alone, so these tests rely on no loader or triangulator.
void add_patch(Scene& scene, const Polygon& corners, int material, int object) {
  Patch patch;
  patch.corner_count = static_cast<int>(corners.size());
  for (int c = 0; c < patch.corner_count; ++c) patch.corners[c] = corners[c];
  Vec3 doubled(0.0);
  for (std::size_t i = 0; i < corners.size(); ++i) {
    doubled += glm::cross(corners[i], corners[(i + 1) % corners.size()]);
  }
  patch.normal = glm::normalize(doubled);
  patch.area = 0.5 * glm::length(doubled);
  patch.material = material;
  patch.object = object;
  patch.line = static_cast<int>(scene.patches.size()) + 1;
  scene.patches.push_back(patch);
}

int add_material(Scene& scene, const Rgb& reflectance, const Rgb& emission) {
  Material material;
  material.name = "material" + std::to_string(scene.materials.size());
  material.reflectance = reflectance;
  material.emission = emission;
  scene.materials.push_back(material);
  return static_cast<int>(scene.materials.size()) - 1;
}

int add_object(Scene& scene, const std::string& name) {
  scene.objects.push_back({name});
  return static_cast<int>(scene.objects.size()) - 1;
}

// The seed's M3: a light at z = 2 facing down, a black square occluder at z = 1, a grey floor.
const Polygon kLight = reversed(rectangle_at_height(-0.5, 0.5, -0.5, 0.5, 2.0));
const Polygon kOccluder = rectangle_at_height(-0.3, 0.3, -0.3, 0.3, 1.0);
const Rgb kLightEmission(2.0, 1.0, 0.5);
const Rgb kFloorReflectance(0.5, 0.6, 0.7);

Scene m3_scene() {
  Scene scene;
  const int floor = add_object(scene, "floor");
  const int occluder = add_object(scene, "occluder");
  const int light = add_object(scene, "light");
  add_patch(scene, rectangle_at_height(-2, 2, -2, 2, 0.0), add_material(scene, kFloorReflectance, Rgb(0.0)),
            floor);
  add_patch(scene, kOccluder, add_material(scene, Rgb(0.0), Rgb(0.0)), occluder);
  add_patch(scene, kLight, add_material(scene, Rgb(0.0), kLightEmission), light);
  return scene;
}

struct Estimate {
  double mean = 0;
  double standard_error = 0;
};

bool segment_hits_convex_polygon(const Vec3& from, const Vec3& to, const Polygon& polygon) {
  Vec3 plane_normal(0.0);
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    plane_normal += glm::cross(polygon[i], polygon[(i + 1) % polygon.size()]);
  }
  const double d_from = glm::dot(from - polygon[0], plane_normal);
  const double d_to = glm::dot(to - polygon[0], plane_normal);
  if ((d_from > 0) == (d_to > 0) || d_from == 0 || d_to == 0) return false;
  const Vec3 hit = from + (d_from / (d_from - d_to)) * (to - from);
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const Vec3 edge = polygon[(i + 1) % polygon.size()] - polygon[i];
    if (glm::dot(glm::cross(edge, hit - polygon[i]), plane_normal) < 0) return false;
  }
  return true;
}

// Visible form factor by its definition: area times the mean kernel over uniform points y of the
// parallelogram source (corners 0, 1, 3 span it), with the segment x-y tested against each occluder.
Estimate monte_carlo_visible_form_factor(const Vec3& x, const Vec3& n, const Polygon& source,
                                         const std::vector<Polygon>& occluders, int samples = 1000000) {
  std::mt19937_64 rng(7340033);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const Vec3 u_axis = source[1] - source[0], v_axis = source[3] - source[0];
  const Vec3 source_normal = glm::normalize(glm::cross(u_axis, v_axis));
  const double area = glm::length(glm::cross(u_axis, v_axis));
  double sum = 0, sum_squares = 0;
  for (int s = 0; s < samples; ++s) {
    const Vec3 y = source[0] + uniform(rng) * u_axis + uniform(rng) * v_axis;
    const Vec3 d = y - x;
    const double r2 = glm::dot(d, d);
    const double cos_x = glm::dot(n, d) / std::sqrt(r2);
    const double cos_y = std::abs(glm::dot(source_normal, d)) / std::sqrt(r2);
    double value = cos_x > 0 ? area * cos_x * cos_y / (kPi * r2) : 0.0;
    for (const Polygon& occluder : occluders) {
      if (value > 0 && segment_hits_convex_polygon(x, y, occluder)) value = 0;
    }
    sum += value;
    sum_squares += value * value;
  }
  Estimate estimate;
  estimate.mean = sum / samples;
  const double variance = sum_squares / samples - estimate.mean * estimate.mean;
  estimate.standard_error = std::sqrt(std::max(variance, 0.0) / samples);
  return estimate;
}

void expect_matches_monte_carlo(const Vec3& x, const Polygon& source, const std::vector<Polygon>& occluders) {
  const Vec3 up(0, 0, 1);
  const double exact = visible_form_factor(x, up, source, occluders);
  const Estimate sampled = monte_carlo_visible_form_factor(x, up, source, occluders);
  EXPECT_NEAR(exact, sampled.mean, 3 * sampled.standard_error + 1e-12)
      << "at (" << x.x << ", " << x.y << ", " << x.z << "), standard error " << sampled.standard_error;
}

TEST(ExactDirectSetup, SeedM3Qualifies) {
  std::string reason;
  const std::optional<ExactDirectSetup> setup = exact_direct_setup(m3_scene(), 0, &reason);
  ASSERT_TRUE(setup.has_value()) << reason;
  EXPECT_EQ(setup->receiver_patches, std::vector<int>{0});
  EXPECT_EQ(setup->receiver_normal, Vec3(0, 0, 1));
  ASSERT_EQ(setup->emitters.size(), 1u);
  EXPECT_EQ(setup->emitters[0].emission, kLightEmission);
  EXPECT_EQ(setup->emitters[0].patch, 2);
  EXPECT_EQ(setup->occluders.size(), 2u);  // the occluder, and the light for any other light
  EXPECT_EQ(setup->occluder_emitter, (std::vector<int>{-1, 0}));
  EXPECT_TRUE(setup->exact_radiosity);
}

TEST(ExactDirectSetup, ReflectingOccluderMakesItTheDirectComponentOnly) {
  Scene scene = m3_scene();
  scene.materials[scene.patches[1].material].reflectance = Rgb(0.3);
  const std::optional<ExactDirectSetup> setup = exact_direct_setup(scene, 0);
  ASSERT_TRUE(setup.has_value());
  EXPECT_FALSE(setup->exact_radiosity);
}

TEST(ExactDirectSetup, RejectsWhatItCannotDo) {
  std::string reason;
  EXPECT_FALSE(exact_direct_setup(m3_scene(), 7, &reason).has_value());
  EXPECT_NE(reason.find("no patches"), std::string::npos) << reason;

  Scene stepped = m3_scene();
  add_patch(stepped, rectangle_at_height(3, 4, 0, 1, 0.1), stepped.patches[0].material, 0);
  EXPECT_FALSE(exact_direct_setup(stepped, 0, &reason).has_value());
  EXPECT_NE(reason.find("not in the plane"), std::string::npos) << reason;

  Scene flipped = m3_scene();
  add_patch(flipped, reversed(rectangle_at_height(3, 4, 0, 1, 0.0)), flipped.patches[0].material, 0);
  EXPECT_FALSE(exact_direct_setup(flipped, 0, &reason).has_value());
  EXPECT_NE(reason.find("same way"), std::string::npos) << reason;

  Scene dark = m3_scene();
  dark.materials[dark.patches[2].material].emission = Rgb(0.0);
  EXPECT_FALSE(exact_direct_setup(dark, 0, &reason).has_value());
  EXPECT_NE(reason.find("emits"), std::string::npos) << reason;
}

TEST(VisibleFormFactor, WithoutOccludersIsThePointFormFactor) {
  const Vec3 up(0, 0, 1);
  for (const Vec3& x : {Vec3(0, 0, 0), Vec3(0.7, -0.2, 0), Vec3(3, 1, 0), Vec3(0.2, 0.1, 1.5)}) {
    EXPECT_DOUBLE_EQ(visible_form_factor(x, up, kLight, {}), point_to_polygon_form_factor(x, up, kLight));
  }
}

TEST(VisibleFormFactor, SeedM3LitUmbraAndPenumbraMatchMonteCarlo) {
  const Vec3 up(0, 0, 1);
  // From the origin the occluder's shadow on the light's plane is [-0.6, 0.6]^2: all of the light.
  EXPECT_EQ(visible_form_factor({0, 0, 0}, up, kLight, {kOccluder}), 0.0);
  // From x = 3 the shadow is [-3.6, -2.4] x [-0.6, 0.6]: none of the light.
  EXPECT_DOUBLE_EQ(visible_form_factor({3, 0, 0}, up, kLight, {kOccluder}),
                   point_to_polygon_form_factor({3, 0, 0}, up, kLight));
  for (const Vec3& x : {Vec3(0, 0, 0), Vec3(0.05, 0.08, 0), Vec3(0.3, 0, 0), Vec3(0.45, 0.2, 0),
                        Vec3(0.6, 0.6, 0), Vec3(3, 0, 0)}) {
    expect_matches_monte_carlo(x, kLight, {kOccluder});
  }
}

TEST(VisibleFormFactor, OccluderPartlyOutsideTheSourcesProjection) {
  const Polygon long_bar = rectangle_at_height(0.2, 1.5, -0.2, 0.2, 1.0);
  const double visible = visible_form_factor({0, 0, 0}, {0, 0, 1}, kLight, {long_bar});
  EXPECT_GT(visible, 0.0);
  EXPECT_LT(visible, point_to_polygon_form_factor({0, 0, 0}, {0, 0, 1}, kLight));
  for (const Vec3& x : {Vec3(0, 0, 0), Vec3(-0.4, 0.3, 0), Vec3(0.8, 0.1, 0)}) {
    expect_matches_monte_carlo(x, kLight, {long_bar});
  }
}

TEST(VisibleFormFactor, TwoOverlappingOccludersAtDifferentHeights) {
  const std::vector<Polygon> occluders = {rectangle_at_height(-0.3, 0.1, -0.3, 0.3, 0.8),
                                          rectangle_at_height(-0.1, 0.4, -0.2, 0.5, 1.3)};
  for (const Vec3& x : {Vec3(0, 0, 0), Vec3(0.3, 0.2, 0), Vec3(-0.5, 0, 0), Vec3(0.6, -0.4, 0)}) {
    expect_matches_monte_carlo(x, kLight, occluders);
  }
}

TEST(VisibleFormFactor, ClosedBoxOccluderOfSixFaces) {
  // A box from z = 0.6 to 1.2: its front and back faces' shadows overlap, so inclusion-exclusion
  // must count each hidden piece of the light once.
  const double lo = -0.25, hi = 0.2, bottom = 0.6, top = 1.2;
  const std::vector<Polygon> box = {
      rectangle_at_height(lo, hi, lo, hi, bottom),
      rectangle_at_height(lo, hi, lo, hi, top),
      {{lo, lo, bottom}, {hi, lo, bottom}, {hi, lo, top}, {lo, lo, top}},
      {{lo, hi, bottom}, {hi, hi, bottom}, {hi, hi, top}, {lo, hi, top}},
      {{lo, lo, bottom}, {lo, hi, bottom}, {lo, hi, top}, {lo, lo, top}},
      {{hi, lo, bottom}, {hi, hi, bottom}, {hi, hi, top}, {hi, lo, top}}};
  for (const Vec3& x : {Vec3(0, 0, 0), Vec3(0.4, 0.1, 0), Vec3(1.0, 0.9, 0), Vec3(-0.7, 0.2, 0)}) {
    expect_matches_monte_carlo(x, kLight, box);
  }
}

TEST(VisibleFormFactor, TriangulatedOccluderEqualsTheWholeQuad) {
  const Polygon quad = rectangle_at_height(-0.2, 0.35, -0.1, 0.3, 1.1);
  const std::vector<Polygon> triangles = {{quad[0], quad[1], quad[2]}, {quad[0], quad[2], quad[3]}};
  for (const Vec3& x : {Vec3(0, 0, 0), Vec3(0.5, 0.2, 0), Vec3(-0.3, -0.6, 0)}) {
    EXPECT_NEAR(visible_form_factor(x, {0, 0, 1}, kLight, triangles),
                visible_form_factor(x, {0, 0, 1}, kLight, {quad}), 1e-13);
  }
}

TEST(VisibleFormFactor, WallCrossingTheReceiverAndSourcePlanes) {
  // A wall from below the floor to above the light: only its part between them blocks.
  const Polygon wall = {{0.3, -1, -0.5}, {0.3, 1, -0.5}, {0.3, 1, 2.5}, {0.3, -1, 2.5}};
  for (const Vec3& x : {Vec3(0, 0, 0), Vec3(0.29, 0.1, 0), Vec3(-0.6, 0, 0), Vec3(0.5, 0, 0)}) {
    expect_matches_monte_carlo(x, kLight, {wall});
  }
}

TEST(VisibleFormFactor, TiltedOccluder) {
  const Polygon tilted = {{-0.4, -0.3, 0.7}, {0.3, -0.3, 1.2}, {0.3, 0.2, 1.4}, {-0.4, 0.2, 0.9}};
  for (const Vec3& x : {Vec3(0, 0, 0), Vec3(0.4, 0.3, 0), Vec3(-0.5, -0.2, 0)}) {
    expect_matches_monte_carlo(x, kLight, {tilted});
  }
}

TEST(VisibleFormFactor, OccluderThroughThePointIsRejected) {
  const Polygon wall_through_x = {{0, -1, -0.5}, {0, 1, -0.5}, {0, 1, 1.5}, {0, -1, 1.5}};
  EXPECT_THROW(visible_form_factor({0, 0, 0}, {0, 0, 1}, kLight, {wall_through_x}), Error);
}

// The Cornell box's floor, light (at the ceiling's height) and two blocks (sides extruded down from
// their tops, no bottoms), plus the ceiling, which lies in the light's plane and so hides nothing.
Scene cornell_floor_light_and_blocks() {
  Scene scene;
  const int white = add_material(scene, Rgb(0.725, 0.71, 0.68), Rgb(0.0));
  const int light = add_material(scene, Rgb(0.0), Rgb(1.0));
  add_patch(scene, {{552.8, 0, 0}, {0, 0, 0}, {0, 0, 559.2}, {549.6, 0, 559.2}}, white,
            add_object(scene, "floor"));
  add_patch(scene, {{556, 548.8, 0}, {556, 548.8, 559.2}, {0, 548.8, 559.2}, {0, 548.8, 0}}, white,
            add_object(scene, "ceiling"));
  add_patch(scene, {{343, 548.8, 227}, {343, 548.8, 332}, {213, 548.8, 332}, {213, 548.8, 227}}, light,
            add_object(scene, "light"));
  const std::vector<Polygon> tops = {{{130, 165, 65}, {82, 165, 225}, {240, 165, 272}, {290, 165, 114}},
                                     {{423, 330, 247}, {265, 330, 296}, {314, 330, 456}, {472, 330, 406}}};
  for (const Polygon& top : tops) {
    const int block = add_object(scene, "block");
    add_patch(scene, top, white, block);
    for (std::size_t i = 0; i < top.size(); ++i) {
      const Vec3 a = top[i], b = top[(i + 1) % top.size()];
      add_patch(scene, {a, {a.x, 0, a.z}, {b.x, 0, b.z}, b}, white, block);
    }
  }
  return scene;
}

TEST(ExactDirectLight, CornellBoxLightToFloorMatchesReferenceTable) {
  const Scene scene = cornell_floor_light_and_blocks();
  std::string reason;
  const std::optional<ExactDirectSetup> setup = exact_direct_setup(scene, 0, &reason);
  ASSERT_TRUE(setup.has_value()) << reason;
  EXPECT_FALSE(setup->exact_radiosity);
  // By reciprocity F(light -> floor) is the floor integral of the point form factor over the light's
  // area; the midpoint rule over the floor quad's bilinear map.
  const std::array<Vec3, 4>& floor = scene.patches[0].corners;
  const int cells = 300;
  double unoccluded = 0, visible = 0;
  for (int i = 0; i < cells; ++i) {
    for (int j = 0; j < cells; ++j) {
      const double u = (i + 0.5) / cells, v = (j + 0.5) / cells;
      const Vec3 x =
          (1 - u) * (1 - v) * floor[0] + u * (1 - v) * floor[1] + u * v * floor[2] + (1 - u) * v * floor[3];
      const Vec3 du = (1 - v) * (floor[1] - floor[0]) + v * (floor[2] - floor[3]);
      const Vec3 dv = (1 - u) * (floor[3] - floor[0]) + u * (floor[2] - floor[1]);
      const double cell_area = glm::length(glm::cross(du, dv)) / (cells * cells);
      unoccluded += cell_area * point_to_polygon_form_factor(x, {0, 1, 0}, setup->emitters[0].polygon);
      visible += cell_area * exact_direct_light(*setup, x, {0, 1, 0}).irradiance.x;
    }
  }
  const double light_area = 130.0 * 105.0;
  EXPECT_NEAR(unoccluded / light_area, 0.2415362002, 1e-6);
  EXPECT_NEAR(visible / light_area, 0.123153, 3 * 0.00002);  // the table's Monte Carlo, 3 standard errors
}

TEST(ExactDirectLight, RadiosityIsReflectanceTimesEmissionTimesVisibleFormFactor) {
  const std::optional<ExactDirectSetup> setup = exact_direct_setup(m3_scene(), 0);
  ASSERT_TRUE(setup.has_value());
  const Vec3 up(0, 0, 1);
  for (const Vec3& x : {Vec3(0, 0, 0), Vec3(0.45, 0.2, 0), Vec3(3, 0, 0)}) {
    const double visible = visible_form_factor(x, up, kLight, {kOccluder});
    const double unoccluded = point_to_polygon_form_factor(x, up, kLight);
    const ExactDirectLight light = exact_direct_light(*setup, x, up);
    EXPECT_NEAR(glm::length(light.irradiance - kLightEmission * visible), 0.0, 1e-15);
    ASSERT_EQ(light.visibility.size(), 1u);
    EXPECT_NEAR(light.visibility[0], visible / unoccluded, 1e-15);
    const Rgb radiosity = exact_direct_radiosity(*setup, x, up, kFloorReflectance, Rgb(0.1));
    const Rgb expected = Rgb(0.1) + kFloorReflectance * kLightEmission * visible;
    EXPECT_NEAR(glm::length(radiosity - expected), 0.0, 1e-15);
  }
  EXPECT_EQ(exact_direct_light(*setup, {0, 0, 0}, up).visibility[0], 0.0);
  EXPECT_EQ(exact_direct_light(*setup, {3, 0, 0}, up).visibility[0], 1.0);
  const double penumbra = exact_direct_light(*setup, {0.45, 0.2, 0}, up).visibility[0];
  EXPECT_GT(penumbra, 0.0);
  EXPECT_LT(penumbra, 1.0);
}

TEST(ExactDirectLight, EmittersAreOneSided) {
  const std::optional<ExactDirectSetup> setup = exact_direct_setup(m3_scene(), 0);
  ASSERT_TRUE(setup.has_value());
  const ExactDirectLight behind = exact_direct_light(*setup, {0, 0, 3}, {0, 0, -1});
  EXPECT_EQ(behind.irradiance, Rgb(0.0));
  EXPECT_EQ(behind.visibility[0], 1.0);
}

TEST(ExactDirectLight, OneEmitterShadowsAnother) {
  // A small light below the occluder hides part of the big light that the occluder leaves.
  Scene scene = m3_scene();
  const Polygon small_light = reversed(rectangle_at_height(0.6, 0.7, -0.1, 0.1, 0.5));
  add_patch(scene, small_light, add_material(scene, Rgb(0.0), Rgb(3.0)), add_object(scene, "small light"));
  const std::optional<ExactDirectSetup> setup = exact_direct_setup(scene, 0);
  ASSERT_TRUE(setup.has_value());
  ASSERT_EQ(setup->emitters.size(), 2u);
  const Vec3 x(0.8, 0.0, 0), up(0, 0, 1);
  const ExactDirectLight light = exact_direct_light(*setup, x, up);
  const Estimate big = monte_carlo_visible_form_factor(x, up, kLight, {kOccluder, small_light});
  const Estimate small = monte_carlo_visible_form_factor(x, up, small_light, {kOccluder});
  EXPECT_LT(big.mean, visible_form_factor(x, up, kLight, {kOccluder}) - 10 * big.standard_error);
  EXPECT_NEAR(light.irradiance.x, 2.0 * big.mean + 3.0 * small.mean,
              3 * std::hypot(2.0 * big.standard_error, 3.0 * small.standard_error));
  EXPECT_GT(light.visibility[0], 0.0);
  EXPECT_LT(light.visibility[0], 1.0);
  EXPECT_EQ(light.visibility[1], 1.0);
}

TEST(ExactDirectLight, MostPenumbralVisibilityFollowsTheSeedsWeight) {
  ExactDirectLight light;
  EXPECT_EQ(light.most_penumbral_visibility(), 1.0);
  light.visibility = {1.0, 0.0, 0.9, 0.3};
  EXPECT_EQ(light.most_penumbral_visibility(), 0.3);
}

TEST(GridErrors, ReferenceAgainstItselfIsZero) {
  const std::vector<Rgb> reference = {{0.2, 0.4, 0.1}, {1.0, 0.5, 0.25}, {0.0, 0.0, 0.0}, {0.3, 0.9, 0.6}};
  const GridErrors errors = grid_errors(reference, reference, {}, {false, true, true, false});
  EXPECT_EQ(errors.rms, 0.0);
  EXPECT_EQ(errors.rms_penumbra, 0.0);
  EXPECT_EQ(errors.max_abs, 0.0);
  EXPECT_EQ(errors.reference_max, 1.0);
  EXPECT_EQ(errors.valid_cells, 4u);
  EXPECT_EQ(errors.penumbra_cells, 2u);
}

TEST(GridErrors, OnePercentBrighterCopy) {
  const std::vector<Rgb> reference = {{0.2, 0.4, 0.1}, {2.0, 0.5, 0.25}, {0.0, 0.0, 0.0}, {0.3, 0.9, 0.6}};
  std::vector<Rgb> brighter;
  for (const Rgb& cell : reference) brighter.push_back(1.01 * cell);
  const GridErrors errors = grid_errors(reference, brighter, {}, {false, true, true, false});
  // Cell errors are 1% of each cell's largest channel: 0.004, 0.02, 0, 0.009; the maximum is 2.
  EXPECT_NEAR(errors.max_abs, 0.01, 1e-14);
  const double rms = std::sqrt((0.004 * 0.004 + 0.02 * 0.02 + 0.0 + 0.009 * 0.009) / 4) / 2.0;
  EXPECT_NEAR(errors.rms, rms, 1e-14);
  const double rms_penumbra = std::sqrt((0.02 * 0.02 + 0.0) / 2) / 2.0;
  EXPECT_NEAR(errors.rms_penumbra, rms_penumbra, 1e-14);
}

TEST(GridErrors, MaskExcludesCells) {
  const std::vector<Rgb> reference = {{0.5, 0.5, 0.5}, {1.0, 1.0, 1.0}, {4.0, 4.0, 4.0}};
  const std::vector<Rgb> test = {{0.6, 0.5, 0.5}, {1.0, 1.0, 0.7}, {100.0, 0.0, 0.0}};
  const GridErrors errors = grid_errors(reference, test, {true, true, false}, {true, false, true});
  // The third cell is neither in the maximum nor in any error; the reference maximum is 1.
  EXPECT_EQ(errors.valid_cells, 2u);
  EXPECT_EQ(errors.penumbra_cells, 1u);
  EXPECT_EQ(errors.reference_max, 1.0);
  EXPECT_NEAR(errors.max_abs, 0.3, 1e-15);
  EXPECT_NEAR(errors.rms, std::sqrt((0.1 * 0.1 + 0.3 * 0.3) / 2), 1e-15);
  EXPECT_NEAR(errors.rms_penumbra, 0.1, 1e-15);
}

TEST(GridErrors, RejectsMismatchedSizesAndZeroReference) {
  const std::vector<Rgb> two(2, Rgb(1.0));
  EXPECT_THROW(grid_errors(two, std::vector<Rgb>(3, Rgb(1.0))), Error);
  EXPECT_THROW(grid_errors(two, two, {true}), Error);
  EXPECT_THROW(grid_errors(std::vector<Rgb>(2, Rgb(0.0)), two), Error);
  EXPECT_THROW(grid_errors(two, two, {false, false}), Error);
}

TEST(PenumbraMask, StrictlyBetweenZeroAndOne) {
  EXPECT_EQ(penumbra_mask({0.0, 1.0, 0.5, 1e-9, 1 - 1e-9}),
            (std::vector<bool>{false, false, true, true, true}));
  EXPECT_EQ(penumbra_mask({0.0, 1.0, 0.5, 1e-9, 1 - 1e-9}, 1e-6),
            (std::vector<bool>{false, false, true, false, false}));
}

}  // namespace
}  // namespace penumbra

// Surfaces in contact (where the kernel is singular and visibility rays start on other surfaces) and
// the same scene at very different scales, checked against exact form factors.
#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/stability/stability_support.h"

namespace penumbra::stability {
namespace {

constexpr double kM2FormFactor = 0.200043776075;  // reference-data.md, exact

const Patch* first_patch_of(const Scene& scene, int object) {
  for (const Patch& p : scene.patches)
    if (p.object == object) return &p;
  return nullptr;
}

bool leaf_inside_xz(const Leaf& leaf, double half_width) {
  for (int i = 0; i < leaf.corner_count; ++i)
    if (std::abs(leaf.corners[i].x) > half_width + 1e-12 || std::abs(leaf.corners[i].z) > half_width + 1e-12)
      return false;
  return true;
}

// M2 (floor Kd 0.5, wall Ke 1 sharing an edge): mean floor radiosity / Kd is the floor-to-wall form
// factor, and it converges to the exact value as Feps shrinks, despite the singular shared edge: the
// error stays under a bound that shrinks with Feps (links carry unbiased estimates, so the error is
// sampling noise and need not fall at every step).
TEST(Contact, M2FloorFormFactorConvergesAsEpsShrinks) {
  const Scene scene = load_obj(example("m2"));
  const int floor = object_named(scene, "floor");
  for (const auto& [eps, bound] : {std::pair{0.02, 0.005}, std::pair{0.005, 0.003}, std::pair{0.001, 0.001}}) {
    SolverSettings settings;
    settings.oracle = "ceb";
    settings.eps = eps;
    const Solution s = solve_scene(scene, settings);
    expect_finite_and_non_negative(s);
    const double form_factor = s.object_mean_radiosity(floor).r / 0.5;
    EXPECT_LT(std::abs(form_factor / kM2FormFactor - 1), bound)
        << "eps " << eps << ": F " << form_factor << " (exact " << kM2FormFactor << ")";
  }
}

// The floor leaves wholly inside |x|, |z| < half_width must stay dark: below 1e-3 of the exact direct
// radiosity at a floor point in full view of the light.
void expect_dark_floor_inside(const std::string& name, double half_width, const Vec3& lit_point) {
  const Scene scene = load_obj(example(name));
  const Solution s = solve_scene(scene, SolverSettings{});
  expect_finite_and_non_negative(s);
  const int floor = object_named(scene, "floor");
  const Patch* light = first_patch_of(scene, object_named(scene, "light"));
  ASSERT_NE(light, nullptr);
  const double lit = 0.5 * point_to_polygon_form_factor(lit_point, {0, 1, 0}, corners_of(*light));
  int inside = 0;
  for (const Leaf& leaf : s.leaves) {
    if (scene.patches[leaf.patch].object != floor || !leaf_inside_xz(leaf, half_width)) continue;
    ++inside;
    EXPECT_LT(leaf.radiosity.r, 1e-3 * lit) << name << ": floor leaf at " << centre_of(leaf).x << ", "
                                            << centre_of(leaf).z << " (lit floor " << lit << ")";
  }
  EXPECT_GT(inside, 0) << name << ": no floor leaf lies wholly inside";
}

// box_on_floor: the box has no bottom and faces out, so the floor under it sees only the backs of its
// faces and receives no light at all; any radiosity there is light leaking through the contact. The
// lit point is in full view of the light (the box's top edge hides it from x < ~1).
TEST(Contact, FloorUnderBoxIsDark) { expect_dark_floor_inside("box_on_floor", 0.5, {1.5, 0, 0}); }

// leg_through_floor: the post's four sides and top enclose the floor inside its footprint, which
// therefore receives no light at all, exactly.
TEST(Contact, FloorInsideLegIsDark) { expect_dark_floor_inside("leg_through_floor", 0.05, {1, 0, 1}); }

// leg_through_floor: the floor around the post receives the light directly (at most the unoccluded
// form factor) and light reflected by the other surfaces (at most their largest radiosity, since the
// form factors of a receiver sum to at most 1). More than that is light created at the contact.
TEST(Contact, FloorBesideLegIsNoBrighterThanItsUnoccludedBound) {
  const Scene scene = load_obj(example("leg_through_floor"));
  const Solution s = solve_scene(scene, SolverSettings{});
  expect_finite_and_non_negative(s);
  const int floor = object_named(scene, "floor");
  const Patch* light = first_patch_of(scene, object_named(scene, "light"));
  ASSERT_NE(light, nullptr);
  constexpr double kd = 0.5, half_post = 0.05, strip = 0.15;
  double brightest_other = 0;
  for (const Leaf& leaf : s.leaves)
    if (scene.patches[leaf.patch].object != floor && !scene.material_of(scene.patches[leaf.patch]).is_emitter())
      brightest_other = std::max(brightest_other, leaf.radiosity.r);
  int beside = 0;
  for (const Leaf& leaf : s.leaves) {
    if (scene.patches[leaf.patch].object != floor || leaf_inside_xz(leaf, half_post)) continue;
    const Vec3 c = centre_of(leaf);
    const double outside = std::max(std::abs(c.x), std::abs(c.z)) - half_post;
    if (outside > strip) continue;
    ++beside;
    // The leaf mean of the direct term, so that a large leaf is not held to its centre's value.
    const double direct = kd * leaf_mean_form_factor(leaf, {0, 1, 0}, corners_of(*light));
    const double bound = direct + kd * brightest_other;
    EXPECT_LE(leaf.radiosity.r, bound * 1.01 + 1e-12)
        << "floor leaf at " << c.x << ", " << c.z << " (" << outside << " from the post): direct " << direct
        << ", reflected at most " << kd * brightest_other;
  }
  EXPECT_GT(beside, 0);
}

// Writes `name` with every vertex v moved to scale * v + shift, beside its MTL.
fs::path moved_copy(const std::string& name, double scale, double shift, const TempDir& dir) {
  const fs::path source = example(name);
  std::istringstream in(read_text(source));
  std::ostringstream out;
  out.precision(17);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("v ", 0) == 0) {
      std::istringstream words(line.substr(2));
      double x, y, z;
      words >> x >> y >> z;
      out << "v " << x * scale + shift << ' ' << y * scale + shift << ' ' << z * scale + shift << '\n';
    } else {
      out << line << '\n';
    }
  }
  std::ostringstream folder_name;
  folder_name << name << "_scale_" << scale << "_shift_" << shift;
  const fs::path folder = dir.path() / folder_name.str();
  fs::create_directories(folder);
  fs::copy_file(source.parent_path() / (name + ".mtl"), folder / (name + ".mtl"));
  std::ofstream(folder / (name + ".obj"), std::ios::binary) << out.str();
  return folder / (name + ".obj");
}

// Per placement (scale, shift), each object's mean radiosity (red), solved at Feps 0.05.
std::vector<std::vector<double>> means_at(const std::string& name, const std::vector<std::pair<double, double>>& placements,
                                          const TempDir& dir) {
  SolverSettings settings;
  settings.eps = 0.05;
  std::vector<std::vector<double>> means;
  for (const auto& [scale, shift] : placements) {
    const Scene scene = load_obj(moved_copy(name, scale, shift, dir));
    const Solution s = solve_scene(scene, settings);
    expect_finite_and_non_negative(s);
    std::vector<double> m;
    for (std::size_t o = 0; o < scene.objects.size(); ++o) m.push_back(s.object_mean_radiosity(static_cast<int>(o)).r);
    means.push_back(m);
  }
  return means;
}

std::vector<std::vector<double>> means_at_scales(const std::string& name, const std::vector<double>& scales,
                                                 const TempDir& dir) {
  std::vector<std::pair<double, double>> placements;
  for (const double scale : scales) placements.emplace_back(scale, 0.0);
  return means_at(name, placements, dir);
}

// Radiosity is invariant under scaling the scene: every tolerance in space is relative to its size.
// Scaling by a power of two changes no bit of the mantissas, so the results must agree to rounding.
TEST(Scale, PowerOfTwoScalesGiveTheSameRadiosity) {
  const TempDir dir;
  for (const std::string name : {"m3", "box_on_floor"}) {
    const std::vector<std::vector<double>> means = means_at_scales(name, {0x1p-10, 1.0, 0x1p10}, dir);
    for (std::size_t o = 0; o < means[1].size(); ++o) {
      EXPECT_NEAR(means[0][o], means[1][o], 1e-12 * means[1][o]) << name << " object " << o << " at scale 2^-10";
      EXPECT_NEAR(means[2][o], means[1][o], 1e-12 * means[1][o]) << name << " object " << o << " at scale 2^10";
    }
  }
}

// Scales of 1e-3 and 1e3 round every coordinate differently. Decisions that used to hang on that
// rounding (which of two equal elements to split, whether an edge-on emitter can light a face) now
// hold at any scale, so what remains is rounding.
TEST(Scale, DecimalScalesGiveTheSameRadiosity) {
  const TempDir dir;
  for (const std::string name : {"m2", "m3", "box_on_floor"}) {
    const std::vector<std::vector<double>> means = means_at_scales(name, {1e-3, 1.0, 1e3}, dir);
    for (std::size_t o = 0; o < means[1].size(); ++o) {
      EXPECT_NEAR(means[0][o], means[1][o], 1e-6 * means[1][o]) << name << " object " << o << " at scale 1e-3";
      EXPECT_NEAR(means[2][o], means[1][o], 1e-6 * means[1][o]) << name << " object " << o << " at scale 1e3";
    }
  }
}

// A scene a million units from its origin: Embree traces in float, where 1e6 leaves a resolution of
// 0.06, far coarser than the ray offsets; rays are handed over about the scene's own centre instead.
TEST(Scale, SceneFarFromTheOriginGivesTheSameRadiosity) {
  const TempDir dir;
  for (const std::string name : {"m3", "box_on_floor"}) {
    const std::vector<std::vector<double>> means = means_at(name, {{1.0, 0.0}, {1.0, 1e6}}, dir);
    for (std::size_t o = 0; o < means[0].size(); ++o)
      EXPECT_NEAR(means[1][o], means[0][o], 1e-6 * means[0][o]) << name << " object " << o << " moved by 1e6";
  }
}

}  // namespace
}  // namespace penumbra::stability

// Properties of the links refinement makes: reciprocity, the seed's Tables I and II (TEB never makes
// more links than CEB), and weighted oracles spending their links in the penumbra.
#include <gtest/gtest.h>

#include <memory>

#include <tbb/global_control.h>

#include "solver/plan/effect_plan.h"
#include "solver/hierarchy/element_tree.h"
#include "solver/refinement/refinement.h"
#include "solver/refinement/oracle.h"
#include "solver/refinement/visibility.h"
#include "tests/solver/test_scenes.h"

namespace penumbra {
namespace {

using testing::load_example;
using testing::settings_for;

// Everything a Refiner refers to, kept alive as long as its links.
struct Refinement {
  SolverSettings settings;
  std::unique_ptr<RefinementOracle> oracle;
  EffectPlan plan;
  std::unique_ptr<VisibilityOracle> visibility;
  std::unique_ptr<Hierarchy> hierarchy;
  std::vector<Link> links;
  std::size_t counted_elements = 0;  // the Refiner's own count, which its memory estimate reads
};

std::unique_ptr<Refinement> refine(const Scene& scene, const SolverSettings& settings) {
  auto r = std::make_unique<Refinement>();
  r->settings = settings;
  r->oracle = make_refinement_oracle(settings.oracle);
  r->plan = plan_effects(scene, r->oracle->weighted());
  if (r->plan.trace_visibility) r->visibility = std::make_unique<VisibilityOracle>(scene);
  r->hierarchy = std::make_unique<Hierarchy>(scene);
  Refiner refiner(*r->hierarchy, r->plan, *r->oracle, r->settings, r->visibility.get(), nullptr);
  std::vector<double> brightness;
  for (const Patch& p : scene.patches) brightness.push_back(scene.material_of(p).is_emitter() ? 1.0 : 0.0);
  r->links = refiner.refine_all(brightness);
  r->counted_elements = refiner.elements();
  return r;
}

// A_r F(r<-s) = A_s F(s<-r), summed over all links between the two patches of M1 and of M2. Where the
// kernel is singular the two directions are estimated independently, from the receiver's and from
// the source's side, so on M2 this checks the estimates, not bookkeeping.
TEST(Reciprocity, AreaTimesFormFactorAgreesBothWays) {
  for (const char* name : {"m1", "m2"}) {
    Scene scene = load_example(name);
    // Make both squares reflect so that links carry light both ways.
    for (Material& m : scene.materials) m.reflectance = Rgb(0.5);
    const auto r = refine(scene, settings_for("ceb", 0.002));
    double forward = 0, backward = 0;
    for (const Link& l : r->links) {
      const double f = l.receiver->area * l.form_factor, b = l.source->area * l.reverse_form_factor;
      forward += f;
      backward += b;
    }
    // Each direction is its own unbiased estimate (a fresh draw per link), so they agree to within
    // their sampling noise, and each lies near the exact value (unit receiver: A F = F).
    EXPECT_NEAR(forward, backward, 3e-3 * forward) << name;
    const double exact = std::string(name) == "m1" ? 0.199824895698 : 0.200043776075;
    EXPECT_NEAR(forward, exact, 3e-3 * exact) << name;
    EXPECT_NEAR(backward, exact, 3e-3 * exact) << name;
  }
}

std::size_t link_count(const Scene& scene, const char* oracle, double eps) {
  return refine(scene, settings_for(oracle, eps))->links.size();
}

// Tables I and II: at every Feps in 0.005..0.010, TEB's links are no more than CEB's.
TEST(SeedTables, TighterBoundNeverMakesMoreLinks) {
  for (const char* name : {"m1", "m2"}) {
    const Scene scene = load_example(name);
    for (double eps = 0.005; eps <= 0.0100001; eps += 0.001) {
      const std::size_t ceb = link_count(scene, "ceb", eps), teb = link_count(scene, "teb", eps);
      EXPECT_LE(teb, ceb) << name << " Feps " << eps;
      EXPECT_GT(teb, 0u);
    }
  }
}

// Fraction of the M3 light visible from a floor point, by brute force over a fine grid of the light
// against the occluder square: independent of the solver's rays.
double visible_fraction(const Vec3& x) {
  const int n = 48;
  int seen = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const Vec3 y(-0.5 + (i + 0.5) / n, 2.0, -0.5 + (j + 0.5) / n);  // light: [-0.5,0.5]^2 at y = 2
      const double t = (1.0 - x.y) / (y.y - x.y);                      // occluder plane y = 1
      const Vec3 p = x + t * (y - x);
      const bool blocked = p.x > -0.25 && p.x < 0.75 && p.z > -0.5 && p.z < 0.5;  // occluder square
      seen += !blocked;
    }
  return static_cast<double>(seen) / (n * n);
}

struct Density {
  double penumbra, elsewhere;  // leaves per unit area
};

Density floor_leaf_density(const Scene& scene, const char* oracle) {
  const Solution s = solve_scene(scene, settings_for(oracle, 0.01));
  const int floor = testing::object_index(scene, "floor");
  double count_in = 0, area_in = 0, count_out = 0, area_out = 0;
  for (const Leaf& leaf : s.leaves) {
    if (scene.patches[leaf.patch].object != floor) continue;
    Vec3 centre(0.0);
    for (int i = 0; i < leaf.corner_count; ++i) centre += leaf.corners[i] / double(leaf.corner_count);
    const double v = visible_fraction(centre);
    if (v > 0.02 && v < 0.98) {
      ++count_in;
      area_in += leaf.area;
    } else {
      ++count_out;
      area_out += leaf.area;
    }
  }
  return {count_in / area_in, count_out / area_out};
}

TEST(WeightedOracles, RefineMoreInsidePenumbrae) {
  const Scene scene = load_example("m3");
  for (auto [plain, weighted] : {std::pair{"teb", "tebw"}, std::pair{"ceb", "cebw"}}) {
    const Density p = floor_leaf_density(scene, plain), w = floor_leaf_density(scene, weighted);
    // The weight is 1 outside penumbrae: there both refine alike; inside, the weighted one more.
    EXPECT_GT(w.penumbra / w.elsewhere, 1.5 * (p.penumbra / p.elsewhere)) << weighted;
    EXPECT_GT(w.penumbra, 1.5 * p.penumbra) << weighted;
  }
}

// Tasks refining different pairs, or the four children of one element, split the same element at the
// same moment; the Refiner's count (what the memory budget is checked against) must still be the
// hierarchy's, counted by walking it. M4's 104 patches make many pairs that share their large patches.
TEST(ElementCount, RefinerCountsEachSplitOnceOnTwoThreads) {
  const tbb::global_control two_threads(tbb::global_control::max_allowed_parallelism, 2);
  const auto r = refine(load_example("m4"), settings_for("tebw", 0.05));
  EXPECT_GT(r->hierarchy->element_count(), 104u);
  EXPECT_EQ(r->counted_elements, r->hierarchy->element_count());
}

}  // namespace
}  // namespace penumbra

// Hierarchical refinement (Hanrahan et al. 1991) driven by a RefinementOracle: starting from every
// pair of patches that face each other and can pass light on, a link is accepted when the oracle's
// bound is <= Feps, else the larger element is split and refinement recurses. Links are two-way: one
// element pair carries light in each direction that the materials allow.
#pragma once

#include <atomic>
#include <cstdint>
#include <vector>

#include "solver/plan/effect_plan.h"
#include "solver/hierarchy/element_tree.h"
#include "solver/progress.h"
#include "solver/refinement/oracle.h"
#include "solver/settings.h"
#include "solver/refinement/visibility.h"

namespace penumbra {

struct Link {
  Element* receiver;
  Element* source;
  double form_factor;          // F(receiver <- source), 0 where that direction carries no light
  double reverse_form_factor;  // F(source <- receiver), likewise
  float visible_fraction;      // of the link's sample rays, both draws (1 where no rays are traced)
  // How much the form factor may vary over the receiver, (k_max - k_min) x source area, per direction:
  // the final gather evaluates a link at each point where this, in units of light, is large.
  float variation;
  float reverse_variation;
};

// Thrown inside refinement when the link or memory budget is exceeded; the caller coarsens.
struct BudgetExceeded {
  bool memory = false;  // the memory budget, not the link budget
};

struct RefinementBudget {
  std::size_t max_links = 0;     // 0 = unlimited
  std::size_t max_bytes = 0;     // 0 = unlimited
};

// The process before any scene (libraries, Embree, TBB), as the memory estimate counts it: a
// --memory-budget must be more than this to hold any scene at all.
constexpr std::size_t kFixedBakeMib = 32;

// The whole bake's memory (hierarchy, links, solve, gather, meshes), estimated from what it holds.
std::size_t estimated_bake_bytes(std::size_t patches, std::size_t pairs, std::size_t elements, std::size_t links);

class Refiner {
 public:
  // brightness: per patch, the largest channel of its current radiosity relative to the brightest
  // emitter (only the BF oracle reads it). visibility may be null when the plan traces no rays.
  Refiner(Hierarchy& hierarchy, const EffectPlan& plan, const RefinementOracle& oracle,
          const SolverSettings& settings, const VisibilityOracle* visibility, ProgressObserver* progress,
          RefinementBudget budget = {});

  // Links from every facing pair of patches, in a fixed order.
  std::vector<Link> refine_all(const std::vector<double>& patch_brightness);
  // Refines existing links again with new brightness (BF); returns whether any link was split.
  bool refine_again(std::vector<Link>& links, const std::vector<double>& element_brightness);

  std::uint64_t rays() const { return rays_.load(); }
  // Elements of the hierarchy so far (the roots and every child split off), as the memory estimate counts them.
  std::size_t elements() const { return element_count_.load(); }
  double min_area() const { return min_area_; }

  // Kernel k(x,y) = cos(theta_x) cos(theta_y) / (pi r^2), without visibility; 0 behind either surface.
  static double kernel(const Vec3& x, const Vec3& nx, const Vec3& y, const Vec3& ny);

 private:
  struct Verdicts;
  // may_touch: the parent pair touched (pairs under a pair that does not touch never do).
  void refine(Element& r, Element& s, std::vector<Link>& out, bool may_touch);
  Verdicts evaluate(Element& r, Element& s, bool touching);
  struct Estimate {
    double forward = 0, backward = 0;  // F(r <- s), F(s <- r)
    double visible_fraction = 1;
  };
  Estimate independent_estimate(const Element& r, const Element& s, bool peaked);
  struct CentreView;
  CentreView view_from_centre(const Element& from, const Vec3& from_normal, const Element& to, const Vec3& to_normal,
                              const std::vector<Vec3>& to_points) const;
  double unsampled_kernel_range(const CentreView& view, const Vec3& from_normal, const Element& to) const;
  double weight_bound(Element& e);
  bool is_crossed(Element& e);
  double brightness_of(const Element& e) const;
  void count_link();
  void count_split();
  bool over_memory_budget() const;

  Hierarchy& hierarchy_;
  const Scene& scene_;
  const EffectPlan& plan_;
  const RefinementOracle& oracle_;
  const SolverSettings& settings_;
  const VisibilityOracle* visibility_;
  ProgressObserver* progress_;
  RefinementBudget budget_;
  double min_area_;
  double touch_tolerance_;
  std::vector<int> emitters_;
  std::vector<std::vector<int>> touching_patches_;  // per patch, the other patches that touch or cross it
  std::vector<double> patch_brightness_;
  const std::vector<double>* element_brightness_ = nullptr;
  std::atomic<std::uint64_t> rays_{0};
  std::atomic<std::size_t> link_count_{0};
  std::atomic<std::size_t> element_count_{0};
  std::size_t pair_count_ = 0;  // initial pairs of the current refinement, for the memory estimate
};

// The minimum element area in force: settings.min_area, or 1e-5 of the scene's total area when 0.
double effective_min_area(const Scene& scene, const SolverSettings& settings);

// Patch pairs that face each other and between which light can pass, p < q, in a fixed order; it stops
// once it has found more than max_pairs (the caller's budget is then exceeded).
std::vector<std::pair<int, int>> initial_pairs(const Scene& scene, std::size_t max_pairs = SIZE_MAX);

}  // namespace penumbra

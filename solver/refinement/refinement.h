// Hierarchical refinement (Hanrahan et al. 1991) driven by a RefinementOracle: starting from every
// pair of patches that face each other and can pass light on, a link is accepted when the oracle's
// bound is <= Feps, else the larger element is split and refinement recurses. Links are two-way: one
// element pair carries light in each direction that the materials allow.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "solver/plan/effect_plan.h"
#include "solver/hierarchy/cluster_tree.h"
#include "solver/hierarchy/element_tree.h"
#include "solver/progress.h"
#include "solver/refinement/oracle.h"
#include "solver/refinement/shaft.h"
#include "solver/settings.h"
#include "solver/refinement/visibility.h"

namespace penumbra {

// 32 bytes: a scene holds millions. Single precision is 1e-7 of a form factor, far below its sampling error.
struct Link {
  Element* receiver;
  Element* source;
  float form_factor;          // F(receiver <- source), 0 where that direction carries no light
  float reverse_form_factor;  // F(source <- receiver), likewise
  float visible_fraction;      // of the link's sample rays, both draws (1 where no rays are traced)
  // How much the form factor may vary over the receiver, (k_max - k_min) x source area, per direction:
  // the final gather evaluates a link at each point where this, in units of light, is large.
  float variation;
  float reverse_variation;
  // v(x,y) = 1 for every x of the receiver and y of the source, known without rays: the pair's shaft
  // holds no patch, or nothing in the scene can occlude.
  bool unoccluded;
};

// One end of a cluster link: a cluster of the cluster tree, or an element of a patch.
struct LinkEnd {
  int node = -1;               // ClusterTree node (an inner one: a leaf is its patch's root element), or -1
  Element* element = nullptr;  // where node is -1
};

// Light exchanged both ways between two ends far enough apart, at least one of them a cluster: every
// surface of one end gathers from the other as from a point source with its surfaces' directional
// intensity (solver/solve/cluster_transfer.h).
struct ClusterLink {
  LinkEnd a, b;
  float visible_fraction;    // of its sample rays between the two ends' surfaces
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
  // clusters: where given, refinement starts from its root (settings.clusters), else from every pair of patches.
  Refiner(Hierarchy& hierarchy, const EffectPlan& plan, const RefinementOracle& oracle,
          const SolverSettings& settings, const VisibilityOracle* visibility, ProgressObserver* progress,
          RefinementBudget budget = {}, const ClusterTree* clusters = nullptr);

  // Links from every facing pair of patches that no cluster link serves, in a fixed order.
  std::vector<Link> refine_all(const std::vector<double>& patch_brightness);
  // The cluster links of the last refine_all, in a fixed order.
  const std::vector<ClusterLink>& cluster_links() const { return cluster_links_; }
  // Refines existing links again with new brightness (BF); returns whether any link was split.
  bool refine_again(std::vector<Link>& links, const std::vector<double>& element_brightness);

  std::uint64_t rays() const { return rays_.load(); }
  // Elements of the hierarchy so far (the roots and every child split off), as the memory estimate counts them.
  std::size_t elements() const { return element_count_.load(); }
  // The penumbra weight's work: elements that cast weight rays, the emitters they cast them toward, and
  // the patches found in those emitters' shafts (none where shaft culling is off).
  std::size_t weight_elements_traced() const { return weight_elements_traced_.load(); }
  std::size_t weight_emitters_traced() const;
  std::size_t weight_occluders() const;
  double min_area() const { return min_area_; }

 private:
  struct Verdicts;
  // From ends x and y down: cluster links where both are far enough apart, else the facing element
  // pairs under them, for refine().
  void descend(const LinkEnd& x, const LinkEnd& y, std::vector<std::pair<Element*, Element*>>& pairs,
               std::size_t max_pairs);
  LinkEnd end_of_node(int node);
  float cluster_visible_fraction(const ClusterLink& link);
  // may_touch: the parent pair touched (pairs under a pair that does not touch never do). parent: the
  // parent pair's shaft search (null: none).
  void refine(Element& r, Element& s, std::vector<Link>& out, bool may_touch, const ShaftSearch* parent);
  // The search for patches that may block rays between a and b (search_shaft, shaft.h).
  ShaftSearch search_shaft_between(const Element& a, const Element& b, const ShaftSearch* parent) const;
  // unoccluded: every sample is visible, no ray is cast.
  Verdicts evaluate(Element& r, Element& s, bool touching, bool unoccluded);
  struct Estimate {
    double forward = 0, backward = 0;  // F(r <- s), F(s <- r)
    double visible_fraction = 1;
  };
  Estimate independent_estimate(const Element& r, const Element& s, bool peaked, bool unoccluded);
  // The same for a pair one of which reaches behind the other's plane (straddles).
  Estimate straddling_estimate(const Element& r, const Element& s, bool unoccluded);
  struct CentreView;
  CentreView view_from_centre(const Element& from, const Vec3& from_normal, const Element& to, const Vec3& to_normal,
                              const std::vector<Vec3>& to_points) const;
  double unsampled_kernel_range(const CentreView& view, const Vec3& from_normal, const Element& to) const;
  double weight_bound(Element& e);
  bool sees_emitter_whole(const Element& e, int emitter);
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
  bool culls_shafts_;                          // rays are traced and --shaft-culling is on
  // The shafts' spatial index where they are culled: the cluster tree refinement descends, or one of its
  // own where it descends none (--clusters off).
  const ClusterTree* shaft_index_ = nullptr;
  std::unique_ptr<ClusterTree> own_shaft_index_;
  double shaft_tolerance_;
  std::mutex weight_stats_mutex_;
  std::vector<char> weight_emitter_traced_;    // per patch, as counted by weight_emitters_traced()
  std::vector<char> weight_occluder_;          // per patch, as counted by weight_occluders()
  std::atomic<std::size_t> weight_elements_traced_{0};
  std::vector<double> patch_brightness_;
  const std::vector<double>* element_brightness_ = nullptr;
  std::atomic<std::uint64_t> rays_{0};
  std::atomic<std::size_t> link_count_{0};
  std::atomic<std::size_t> element_count_{0};
  std::size_t pair_count_ = 0;  // initial pairs and cluster links of the current refinement, for the memory estimate
  const ClusterTree* clusters_;
  std::vector<ClusterLink> cluster_links_;
  // Per cluster node: whether a patch under it emits, and whether one is crossed by another surface.
  std::vector<char> node_emits_, node_crossed_;
};

// The minimum element area in force: settings.min_area, or 1e-5 of the scene's total area when 0.
double effective_min_area(const Scene& scene, const SolverSettings& settings);

// Patch pairs that face each other and between which light can pass, p < q, in a fixed order; it stops
// once it has found more than max_pairs (the caller's budget is then exceeded).
std::vector<std::pair<int, int>> initial_pairs(const Scene& scene, std::size_t max_pairs = SIZE_MAX);

}  // namespace penumbra

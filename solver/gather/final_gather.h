// The final gather (the "local pass" of Lischinski, Tampieri & Greenberg 1993; Smits, Arvo &
// Greenberg 1994): radiosity at an output point evaluated from the solved hierarchy rather than
// interpolated between leaves,
//   B(x) = E + rho [ sum over the links of x's leaf and its ancestors of F(x -> s) V(x, s) B_s ] + R(x),
// F(x -> s) Lambert's exact point-to-polygon form factor and R(x) the smooth reconstruction of what
// cluster links carry (scaled by each leaf's form-factor correction, as the solve does). V(x, s) is the
// kernel-weighted visible fraction of stratified shadow rays toward s along links from emitters wherever
// rays are traced, and along each element's links whose light may vary most over it (rho_r B_s times
// the kernel's range (k_max - k_min) A_s, plus the unoccluded form factor where the link's samples saw
// it partly blocked), until what the others may vary by, together, is within gather_eps of the largest
// reflected radiosity; elsewhere it is the link's own samples' visible fraction. A source near x is
// taken as the sum over its children, down to its leaves, where their radiosity differs.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "solver/hierarchy/element_tree.h"
#include "solver/progress.h"
#include "solver/reconstruction/reconstruction.h"
#include "solver/refinement/refinement.h"
#include "solver/refinement/visibility.h"
#include "solver/settings.h"

namespace penumbra {

// Shadow rays from a point toward a source: a first round, and a second where the first disagrees.
struct RayRounds {
  int first = 0, second = 0;
};

// What the solve hands the gather: it keeps the hierarchy, the links and the visibility alive.
struct SolvedHierarchy {
  std::unique_ptr<Hierarchy> hierarchy;
  std::vector<Link> links;
  std::vector<Rgb> radiosity;        // per Element::index
  std::vector<double> leaf_scale;    // per Element::index (leaves only)
  std::vector<double> spread;        // per Element::index: area over uncovered area (SolveResult::spread)
  std::vector<Rgb> cluster_irradiance;  // per Element::index: what its cluster links bring (empty: none)
  std::unique_ptr<VisibilityOracle> visibility;  // null where the plan traces no rays
};

class FinalGather {
 public:
  // Reports the gather at the leaves as phase "gather" (progress may be null).
  FinalGather(const Scene& scene, SolvedHierarchy solved, const SolverSettings& settings, ProgressObserver* progress);

  // Radiosity at a point of a patch; thread-safe, and the same bits whatever thread asks.
  Rgb at(int patch, const Vec3& point) const;

  std::uint64_t rays() const { return rays_.load(std::memory_order_relaxed); }
  // Link directions traced at each point (emitters', and those whose light may vary over their receiver).
  std::size_t gathered_links() const { return gathered_link_count_; }
  // Everything the visibility oracle has traced: refinement's rays and the gather's so far.
  VisibilityWork visibility_work() const { return solved_.visibility ? solved_.visibility->work() : VisibilityWork{}; }

 private:
  struct GatheredSource {
    const Element* source;
    float visible_fraction;  // of the link's own samples
    bool emitter;
    bool unoccluded;         // the link's shaft holds no patch: every point of its receiver sees all of it
    bool traced;             // rays at each point (emitters', and the element's links that may vary most)
  };
  // Per element: what the form factor from a far point needs.
  struct SourceShape {
    Vec3 centre;
    double radius;          // of the smallest sphere about the centre holding the corners
    double radius_squared;
  };
  // Per leaf: the light of its corner links at each corner, computed once, by whichever thread first asks.
  struct CornerLight {
    std::once_flag once[4];
    Rgb value[4];
  };
  const Element& leaf_at(int patch, const Vec3& point) const;
  // interpolate: links whose form factor alone varies come from the leaf's corners (the outputs); else
  // every link at the point (the gather at the leaves).
  Rgb evaluate(int patch, const Vec3& point, bool interpolate) const;
  bool from_corners(const GatheredSource& g, const Element& leaf) const;
  Rgb links_at(const Element& leaf, const Vec3& x, const Vec3& n, bool on_leaf, bool corner_links) const;
  Rgb corner_light(const Element& leaf, int corner) const;
  double form_factor(const Vec3& x, const Vec3& n, const Element& source) const;
  Rgb source_light(const Vec3& x, const Vec3& n, const Element& source, double f, bool emitter) const;
  void measure_source_variation();
  void gather_leaves(ProgressObserver* progress);
  // A link traced at a point: its rays, and what they found.
  struct TracedLink {
    const Element* source;
    RayRounds rays;
    double weighted_visible = 0, weighted_total = 0;
    int visible_count = 0, cast = 0;
    double visible_fraction = 0;
  };
  void visible_fractions(const Vec3& x, const Vec3& n, std::vector<TracedLink>& links) const;

  const Scene& scene_;
  SolvedHierarchy solved_;
  RayRounds emitter_rays_, indirect_rays_;
  std::uint64_t number_;                     // this gather's, unique in the process (its cached ray targets)
  static inline std::atomic<std::uint64_t> next_number_{1};
  std::vector<std::size_t> gathered_begin_;  // gathered links into element e: [begin[e], begin[e+1])
  std::vector<GatheredSource> gathered_;
  std::vector<SourceShape> shapes_;          // per Element::index
  std::size_t gathered_link_count_ = 0;
  std::unique_ptr<CornerLight[]> corner_light_;  // per Element::index
  ConformingMesh remainder_;                 // R(x): what the links not gathered carry, reconstructed
  std::vector<float> source_variation_;      // per Element::index: how far its children stray from its mean
  mutable std::atomic<std::uint64_t> rays_{0};
};

}  // namespace penumbra

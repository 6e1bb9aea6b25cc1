#include "solver/gather/final_gather.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

#include "solver/math/geometry.h"
#include "solver/refinement/uncovered.h"
#include "solver/refinement/form_factor.h"
#include "solver/refinement/sampling.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace penumbra {
namespace {

// How far, relative to the scene, a point may lie off its leaf's plane and still count as one of its
// points: above single precision's rounding of mesh vertices, below the rays' lift off the surface (1e-5).
constexpr double kOnSurface = 1e-6;
// A source farther than this many times its radius is a point source to the gather: Lambert's exact
// formula differs from the differential one by about (radius / distance)^2, here 0.16%.
constexpr double kFarSourceRadii = 25;
// Nearer, but farther than this many radii and wholly above the horizon, a source's form factor is
// taken by quadrature of the kernel (quadrature_form_factor: within 0.003% of Lambert's formula).
constexpr double kQuadratureSourceRadii = 4;
// From this many radii a coarser rule suffices (QuadratureOrder::far: within 0.1%, under the 0.16% of
// the differential formula that takes over at kFarSourceRadii).
constexpr double kFarQuadratureSourceRadii = 8;
// Toward a source that does not emit, the first round casts this many times fewer rays than toward an
// emitter: reflected light is dimmer and its shadows softer (M4: the same floor error, 0.8 s sooner).
constexpr int kIndirectRayDivisor = 4;
// Where the first round disagrees, the second casts this many times its rays toward an emitter, and as
// many again toward any other source (24 Dec: the Cornell faces and M4's floor the same as with three
// times, room938 30.8 s instead of 36.7 s).
constexpr int kEmitterSecondRound = 3;
constexpr int kIndirectSecondRound = 1;
// A link's light is interpolated from a leaf's corners only from sources farther from the leaf than
// this many times their two radii together: across the leaf the light is then near enough linear that
// the corners miss under 0.3% of it (Cornell, empty box: the same face means as every link per point;
// at 4 radii its ceiling comes out 0.04% darker, at 2 0.2%).
constexpr double kCornerSourceReach = 6;
// A source nearer a point than kOpenSourceRadii times its radius is opened into its children, down
// to its leaves, wherever their radiosity differs: the point sees its nearest part most, and F(x -> s)
// times s's mean misses how light and kernel vary together over s (the top of a wall, dim where the
// lamp grazes it, is most of what the ceiling beside it sees: there the empty box's ceiling read 12%
// more, and within it 1-2% less, than rho times the mean of what its cosine rays meet). Out to
// kWholeSourceRadii the two are blended, so that no output steps where a source opens. (At 4 and 6
// radii the empty box's ceiling agrees with what it sees about 0.3% better, and the Cornell
// lightmap bake takes 48 s instead of 37 s.)
constexpr double kOpenSourceRadii = 3;
constexpr double kWholeSourceRadii = 4.5;
// Children whose radiosity differs from their parent's by less than this share of it leave it whole.
constexpr double kOpenSourceVariation = 0.01;
// A corner whose weight at a point is below this is left out (the point is its leaf's vertex or edge).
constexpr double kNegligibleWeight = 1e-6;
// Rays that decide whether a point of a partly buried leaf is itself buried (at most: the first that
// meets the front of a surface ends the test).
constexpr int kBuriedTestRays = 8;

// How far inside an element's outline a point lies (negative outside), in the element's plane.
double inside_margin(const Element& e, const Vec3& normal, const Vec3& point) {
  double margin = HUGE_VAL;
  for (int i = 0; i < e.corner_count; ++i) {
    const Vec3& a = e.corners[i];
    const Vec3 edge = e.corners[(i + 1) % e.corner_count] - a;
    const double length = glm::length(edge);
    if (length > 0) margin = std::min(margin, glm::dot(glm::cross(edge, point - a), normal) / length);
  }
  return margin;
}

}  // namespace

FinalGather::FinalGather(const Scene& scene, SolvedHierarchy solved, const SolverSettings& settings, ProgressObserver* progress)
    : scene_(scene),
      solved_(std::move(solved)),
      emitter_rays_{settings.gather_rays, kEmitterSecondRound * settings.gather_rays},
      indirect_rays_{std::max(1, settings.gather_rays / kIndirectRayDivisor),
                     kIndirectSecondRound * std::max(1, settings.gather_rays / kIndirectRayDivisor)},
      number_(next_number_++) {
  const Hierarchy& hierarchy = *solved_.hierarchy;
  const std::size_t element_count = solved_.radiosity.size();
  // The reference is the largest reflected radiosity: what texels show, not the lamp's own.
  double reflected_max = 0;
  for (int p = 0; p < hierarchy.patch_count(); ++p)
    for_each_element(hierarchy.root(p), [&](const Element& e) {
      if (e.is_leaf()) reflected_max = std::max(reflected_max, max_channel(solved_.radiosity[e.index] - scene_.material_of(scene_.patches[p]).emission));
    });
  const double threshold = settings.gather_eps * reflected_max;
  const auto is_emitter = [&](const Element& e) { return scene_.material_of(scene_.patches[e.patch]).is_emitter(); };
  // Where rays are traced, links from emitters are always gathered, those that the samples saw no part
  // of included (refinement keeps them): samples may miss a shadow, or light, that rays from the point
  // find. Rays go toward the link's own piece of the emitter, which the refinement made small where
  // the emitter is seen through an opening.
  const auto traced_emitter = [&](const Element& source) { return solved_.visibility && is_emitter(source); };
  // A link's bound on how much its light may vary over its receiver, in units of light: the kernel's
  // range, and where its samples saw it partly blocked its whole unoccluded form factor, since any point
  // may see all of it or none.
  const auto variation_bound = [&](const Element& receiver, const Element& source, double form_factor,
                                   double kernel_variation, float visible_fraction) {
    const double rho = max_channel(scene_.material_of(scene_.patches[receiver.patch]).reflectance);
    const double occluded = visible_fraction < 1 && visible_fraction > 0 ? form_factor / visible_fraction : 0.0;
    return rho * max_channel(solved_.radiosity[source.index]) * (kernel_variation + occluded);
  };

  // Per element, every link that carries light to it, evaluated at each point with the point's exact
  // form factor: a remainder interpolated between leaves would blend in light that a neighbour keeps
  // there and this leaf gathers (10-20% too bright along the Cornell box's walls).
  std::vector<std::size_t> count(element_count + 1, 0);
  std::vector<Rgb> remainder(element_count, Rgb(0.0));
  const auto carries = [&](double form_factor, const Element& source) {
    return form_factor > 0 || traced_emitter(source);
  };
  for (const Link& l : solved_.links) {
    if (carries(l.form_factor, *l.source)) ++count[l.receiver->index];
    if (carries(l.reverse_form_factor, *l.receiver)) ++count[l.source->index];
  }
  gathered_begin_.assign(element_count + 1, 0);
  for (std::size_t e = 0; e < element_count; ++e) gathered_begin_[e + 1] = gathered_begin_[e] + count[e];
  gathered_.resize(gathered_begin_.back());
  std::vector<float> bound(gathered_.size());
  std::vector<std::size_t> fill(gathered_begin_.begin(), gathered_begin_.end() - 1);
  for (const Link& l : solved_.links) {
    if (carries(l.form_factor, *l.source)) {
      const std::size_t i = fill[l.receiver->index]++;
      gathered_[i] = {l.source, l.visible_fraction, is_emitter(*l.source), l.unoccluded, traced_emitter(*l.source)};
      bound[i] = static_cast<float>(variation_bound(*l.receiver, *l.source, l.form_factor, l.variation, l.visible_fraction));
    }
    if (carries(l.reverse_form_factor, *l.receiver)) {
      const std::size_t i = fill[l.source->index]++;
      gathered_[i] = {l.receiver, l.visible_fraction, is_emitter(*l.receiver), l.unoccluded, traced_emitter(*l.receiver)};
      bound[i] = static_cast<float>(variation_bound(*l.source, *l.receiver, l.reverse_form_factor, l.reverse_variation, l.visible_fraction));
    }
  }
  // Per element, rays along its links of largest bound until what the others may vary by, together,
  // is within the threshold: many links each below it can still shade a point beside a box.
  std::vector<std::size_t> order;
  for (std::size_t e = 0; e < element_count; ++e) {
    const std::size_t begin = gathered_begin_[e], end = gathered_begin_[e + 1];
    double untraced = 0;
    order.clear();
    for (std::size_t i = begin; i < end; ++i)
      if (!gathered_[i].traced) untraced += bound[i], order.push_back(i);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return bound[a] != bound[b] ? bound[a] > bound[b] : a < b; });
    for (std::size_t k = 0; k < order.size() && untraced > threshold; ++k) {
      gathered_[order[k]].traced = true;
      untraced -= bound[order[k]];
    }
  }
  for (const GatheredSource& g : gathered_) gathered_link_count_ += g.traced;

  shapes_.resize(element_count);
  for (int p = 0; p < hierarchy.patch_count(); ++p)
    for_each_element(hierarchy.root(p), [&](const Element& e) {
      const Vec3 centre = corner_mean(e.corners, e.corner_count);
      double radius_squared = 0;
      for (int i = 0; i < e.corner_count; ++i) radius_squared = std::max(radius_squared, glm::dot(e.corners[i] - centre, e.corners[i] - centre));
      shapes_[e.index] = {centre, std::sqrt(radius_squared), radius_squared};
    });

  // Cluster links join far surfaces, whose light is smooth: it belongs to the remainder.
  for (std::size_t e = 0; e < solved_.cluster_irradiance.size(); ++e) remainder[e] += solved_.cluster_irradiance[e];
  // The remainder pushed down to the leaves, scaled and reflected as the solve does, reconstructed smoothly.
  std::vector<Leaf> leaves;
  std::vector<std::size_t> patch_leaf_begin;
  for (int p = 0; p < hierarchy.patch_count(); ++p) {
    patch_leaf_begin.push_back(leaves.size());
    const Rgb rho = scene_.material_of(scene_.patches[p]).reflectance;
    const auto push = [&](const Element& e, Rgb from_above, auto& self) -> void {
      const Rgb down = from_above + solved_.spread[e.index] * remainder[e.index];
      if (e.is_leaf()) {
        // A leaf nothing can see receives nothing, as in the solve.
        const double share = solved_.spread[e.index] > 0 ? solved_.leaf_scale[e.index] : 0.0;
        leaves.push_back({p, e.corner_count, e.corners, e.area, share * rho * down});
        return;
      }
      for (const auto& child : e.children) self(*child, down, self);
    };
    push(hierarchy.root(p), Rgb(0.0), push);
  }
  patch_leaf_begin.push_back(leaves.size());
  remainder_ = build_conforming_mesh(scene_, leaves, patch_leaf_begin);
  // The gather at the leaves opens near sources by the solve's values, the outputs by its own.
  measure_source_variation();
  if (settings.leaf_gather == LeafGather::on) {
    gather_leaves(progress);
    measure_source_variation();
  }
  corner_light_ = std::make_unique<CornerLight[]>(element_count);
}

// Per element, how far its children's radiosity strays from its mean (relative, largest channel).
void FinalGather::measure_source_variation() {
  source_variation_.assign(solved_.radiosity.size(), 0.0f);
  for (int p = 0; p < solved_.hierarchy->patch_count(); ++p)
    for_each_element(solved_.hierarchy->root(p), [&](const Element& e) {
      const Rgb& whole = solved_.radiosity[e.index];
      const double scale = max_channel(whole);
      if (e.is_leaf() || !(scale > 0)) return;
      double variation = 0;
      for (const auto& child : e.children) variation = std::max(variation, max_channel(glm::abs(solved_.radiosity[child->index] - whole)));
      source_variation_[e.index] = static_cast<float>(variation / scale);
    });
}

// F(x -> s) B_s, f being F(x -> s), with s opened into its children where x is near it and their
// radiosity differs (kOpenSourceRadii, kWholeSourceRadii).
Rgb FinalGather::source_light(const Vec3& x, const Vec3& n, const Element& source, double f, bool emitter) const {
  const Rgb& b = solved_.radiosity[source.index];
  if (emitter || source.is_leaf() || source_variation_[source.index] <= kOpenSourceVariation) return f * b;
  const SourceShape& shape = shapes_[source.index];
  const Vec3 d = shape.centre - x;
  const double distance_squared = glm::dot(d, d);
  if (distance_squared >= kWholeSourceRadii * kWholeSourceRadii * shape.radius_squared) return f * b;
  const double radii = std::sqrt(distance_squared / shape.radius_squared);
  Rgb opened(0.0);
  for (const auto& child : source.children) {
    const double part = form_factor(x, n, *child);
    if (part > 0) opened += source_light(x, n, *child, part, emitter);
  }
  const double whole_share = std::clamp((radii - kOpenSourceRadii) / (kWholeSourceRadii - kOpenSourceRadii), 0.0, 1.0);
  return whole_share * f * b + (1 - whole_share) * opened;
}

// One Jacobi step of the gather at the leaves: every leaf light can reach, wholly uncovered, takes the
// gather at its centre, and elements above take their leaves' uncovered-area mean, as the solve's
// pull does. One step, not a solve: repeated, the values drift toward the centres' collocation
// solution (the Cornell faces from 0.58% to 0.69% mean error in three), away from the leaves' means.
void FinalGather::gather_leaves(ProgressObserver* progress) {
  const Hierarchy& hierarchy = *solved_.hierarchy;
  std::vector<const Element*> reached;
  for (int p = 0; p < hierarchy.patch_count(); ++p)
    for_each_element(hierarchy.root(p), [&](const Element& e) {
      // A partly covered leaf's centre may be buried: it keeps the solve's mean over its uncovered part.
      if (e.is_leaf() && solved_.spread[e.index] > 0 && e.uncovered >= 1) reached.push_back(&e);
    });
  std::vector<Rgb> gathered(reached.size());
  PhaseCounter counter(progress, "gather", reached.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, reached.size(), 64), [&](const auto& range) {
    enable_flush_to_zero();
    // At the centroid: a triangle's point(0.5, 0.5) is the midpoint of its edge c1-c2.
    for (std::size_t k = range.begin(); k != range.end(); ++k) gathered[k] = evaluate(reached[k]->patch, corner_mean(reached[k]->corners, reached[k]->corner_count), false);
    counter.add(range.size());
  });
  for (std::size_t k = 0; k < reached.size(); ++k) solved_.radiosity[reached[k]->index] = gathered[k];
  for (int p = 0; p < hierarchy.patch_count(); ++p) {
    const auto pull = [&](const Element& e, auto& self) -> double {
      const double uncovered_area = solved_.spread[e.index] > 0 ? e.area / solved_.spread[e.index] : 0.0;
      if (e.is_leaf()) return uncovered_area;
      Rgb sum(0.0);
      for (const auto& child : e.children) {
        const double weight = self(*child, self);
        sum += weight * solved_.radiosity[child->index];
      }
      if (uncovered_area > 0) solved_.radiosity[e.index] = sum / uncovered_area;
      return uncovered_area;
    };
    pull(hierarchy.root(p), pull);
  }
}

const Element& FinalGather::leaf_at(int patch, const Vec3& point) const {
  const Element* e = &solved_.hierarchy->root(patch);
  const Vec3& normal = scene_.patches[patch].normal;
  while (!e->is_leaf()) {
    const Element* best = e->children[0].get();
    double best_margin = -HUGE_VAL;
    for (const auto& child : e->children) {
      const double margin = inside_margin(*child, normal, point);
      if (margin > best_margin) best_margin = margin, best = child.get();
    }
    e = best;
  }
  return *e;
}

// F(x -> s): Lambert's formula, or quadrature or the differential formula where s is far enough for them
// to agree (the gather evaluates every link at every point: the exact formula's arc tangents would be most
// of its time).
double FinalGather::form_factor(const Vec3& x, const Vec3& n, const Element& source) const {
  const SourceShape& shape = shapes_[source.index];
  const Vec3& source_normal = scene_.patches[source.patch].normal;
  const Vec3 d = shape.centre - x;
  // Behind the source's plane nothing arrives (Lambert's formula alone would count the source's back).
  const double cos_there = -glm::dot(source_normal, d);
  if (cos_there <= 0) return 0;
  const double distance_squared = glm::dot(d, d);
  if (distance_squared > kFarSourceRadii * kFarSourceRadii * shape.radius_squared)
    return source.area * form_factor_kernel(x, n, shape.centre, source_normal);
  // A source wholly above the horizon needs no clipping.
  const double height = glm::dot(n, d);
  if (distance_squared > kQuadratureSourceRadii * kQuadratureSourceRadii * shape.radius_squared && height > 0 &&
      height * height > shape.radius_squared)
    return quadrature_form_factor(x, n, source.corners, source.corner_count, source_normal,
                                  distance_squared > kFarQuadratureSourceRadii * kFarQuadratureSourceRadii * shape.radius_squared
                                      ? QuadratureOrder::far : QuadratureOrder::near);
  return point_to_polygon_form_factor(x, n, source.corners, source.corner_count);
}

namespace {

// The stratified points of a source element that every point's rays aim at, two rounds of them: a pure
// function of (gather, key, patch, rays), kept per thread since consecutive points trace the same
// sources (drawing them anew was a tenth of a bake). The gather's number tells apart elements of
// another scene, solved earlier in the process, that have the same key.
struct TargetPattern {
  std::uint64_t gather = 0, key = 0;
  int patch = -1;
  RayRounds rays;
  std::vector<Vec3> rounds[2];
};

const std::vector<Vec3>& target_pattern(std::uint64_t gather, const Element& element, RayRounds rays, int round) {
  constexpr std::size_t kSlots = 1024;
  // Larger patterns (--gather-rays above this) share one slot, so a thread's cache stays a few MiB.
  constexpr int kCachedRays = 64;
  thread_local std::vector<TargetPattern> cache(kSlots);
  const std::size_t index = rays.first > kCachedRays ? 0 : (element.key ^ (element.key >> 17) ^ static_cast<std::uint64_t>(element.patch) * 0x9E3779B1u) % kSlots;
  TargetPattern& slot = cache[index];
  if (slot.gather != gather || slot.key != element.key || slot.patch != element.patch || slot.rays.first != rays.first ||
      slot.rays.second != rays.second) {
    SampleRng rng(mix_seed(element.key, static_cast<std::uint64_t>(element.patch)));
    const int counts[2] = {rays.first, rays.second};
    for (int r = 0; r < 2; ++r) {
      slot.rounds[r].clear();
      for (const auto& [u, v] : stratified_unit_square(counts[r], rng)) slot.rounds[r].push_back(element.point(u, v));
    }
    slot.gather = gather, slot.key = element.key, slot.patch = element.patch, slot.rays = rays;
  }
  return slot.rounds[round];
}

}  // namespace

// V(x, s) for every traced link at x: the share of the unoccluded kernel from its source s that reaches
// x, from rays.first stratified rays toward s, and rays.second more where the first ones disagree. Every
// point aims at the same points of s, so V changes only where a ray crosses a silhouette: smooth
// shadows, no grain, and no jump between neighbouring points that link the same pieces of the emitter.
// The rays of all the links go out in full packets of 16 (a link toward a dim source casts 8).
void FinalGather::visible_fractions(const Vec3& x, const Vec3& n, std::vector<TracedLink>& links) const {
  struct Lane {
    Vec3 target, normal;
    std::size_t link;
  };
  std::vector<Lane> lanes;
  std::uint64_t cast = 0;
  for (int round = 0; round < 2; ++round) {
    lanes.clear();
    for (std::size_t l = 0; l < links.size(); ++l) {
      TracedLink& t = links[l];
      if (round == 1 && (t.visible_count == 0 || t.visible_count == t.cast)) continue;
      // Copied out: a later link's pattern may take this one's cache slot.
      const Vec3& normal = scene_.patches[t.source->patch].normal;
      for (const Vec3& target : target_pattern(number_, *t.source, t.rays, round)) lanes.push_back({target, normal, l});
    }
    for (std::size_t start = 0; start < lanes.size(); start += 16) {
      const int count = static_cast<int>(std::min<std::size_t>(16, lanes.size() - start));
      Vec3 to[16], to_normals[16];
      bool visible[16];
      for (int i = 0; i < count; ++i) to[i] = lanes[start + i].target, to_normals[i] = lanes[start + i].normal;
      solved_.visibility->visible(x, n, to, to_normals, count, visible);
      for (int i = 0; i < count; ++i) {
        TracedLink& t = links[lanes[start + i].link];
        const double k = form_factor_kernel(x, n, to[i], to_normals[i]);
        t.weighted_total += k;
        if (visible[i]) t.weighted_visible += k, ++t.visible_count;
        ++t.cast;
      }
    }
    cast += lanes.size();
  }
  rays_.fetch_add(cast, std::memory_order_relaxed);
  for (TracedLink& t : links)
    t.visible_fraction = t.weighted_total > 0 ? t.weighted_visible / t.weighted_total : static_cast<double>(t.visible_count) / t.cast;
}

// Whether a link's light at points of a leaf is taken from the leaf's corners: neither an emitter's
// (direct light is resolved per point) nor traced (its shadows are), so its form factor is all that
// varies, and its source far enough from the leaf for that to be smooth across it.
bool FinalGather::from_corners(const GatheredSource& g, const Element& leaf) const {
  if (g.emitter || (g.traced && solved_.visibility && g.visible_fraction < 1)) return false;
  const SourceShape& here = shapes_[leaf.index];
  const SourceShape& there = shapes_[g.source->index];
  const Vec3 gap = there.centre - here.centre;
  const double reach = here.radius + there.radius;
  return glm::dot(gap, gap) > kCornerSourceReach * kCornerSourceReach * reach * reach;
}

// What the links of x's leaf and its ancestors bring to x, those whose light is taken from the corners
// (from_corners) or the others (per point).
Rgb FinalGather::links_at(const Element& leaf, const Vec3& x, const Vec3& n, bool on_leaf, bool corner_links) const {
  struct Carried {
    const GatheredSource* link;
    double form_factor, visible_fraction;
    std::size_t traced;  // index into `traced`, or none
  };
  constexpr std::size_t kUntraced = SIZE_MAX;
  std::vector<Carried> carried;
  std::vector<TracedLink> traced;
  for (const Element* e = &leaf; e; e = e->parent) {
    for (std::size_t i = gathered_begin_[e->index]; i < gathered_begin_[e->index + 1]; ++i) {
      const GatheredSource& g = gathered_[i];
      if (from_corners(g, leaf) != corner_links) continue;
      // Rays only where the link may be occluded: where its shaft holds a patch, toward emitters always,
      // elsewhere where its samples saw a blocker.
      const bool trace = g.traced && solved_.visibility && !(g.unoccluded && on_leaf) && (g.emitter || g.visible_fraction < 1);
      const double f = form_factor(x, n, *g.source);
      if (f <= 0) continue;
      if (trace) {
        carried.push_back({&g, f, 0.0, traced.size()});
        traced.push_back({g.source, g.emitter ? emitter_rays_ : indirect_rays_});
        continue;
      }
      // Untraced, the link's samples' visible fraction stands for the point's, taken over the part of
      // the receiver that light can reach.
      carried.push_back({&g, f, g.unoccluded ? 1.0 : std::min(1.0, g.visible_fraction * solved_.spread[e->index]), kUntraced});
    }
  }
  if (!traced.empty()) visible_fractions(x, n, traced);
  Rgb gathered(0.0);
  for (const Carried& c : carried) {
    const double v = c.traced == kUntraced ? c.visible_fraction : traced[c.traced].visible_fraction;
    gathered += v * source_light(x, n, *c.link->source, c.form_factor, c.link->emitter);
  }
  return gathered;
}

// The corner links' light at a leaf's corner, each corner evaluated once, a hair inside the leaf.
Rgb FinalGather::corner_light(const Element& leaf, int corner) const {
  CornerLight& cache = corner_light_[leaf.index];
  std::call_once(cache.once[corner], [&] {
    const Vec3& normal = scene_.patches[leaf.patch].normal;
    const Vec3 c = leaf.corners[corner];
    const Vec3 towards_centre = corner_mean(leaf.corners, leaf.corner_count) - c;
    const double distance = glm::length(towards_centre);
    const Vec3 x = c + std::min(0.5 * distance, 1e-6 * scene_.size()) / distance * towards_centre;
    cache.value[corner] = links_at(leaf, x, normal, true, true);
  });
  return cache.value[corner];
}

namespace {

// The weights of a point of a leaf on its corners: barycentric on triangles, inverse bilinear on quads
// (the leaf's own parameterisation, polygon_point), clamped to the leaf.
std::array<double, 4> corner_weights(const Element& leaf, const Vec3& normal, const Vec3& x) {
  const auto& c = leaf.corners;
  if (leaf.corner_count == 3) {
    const double whole = glm::dot(glm::cross(c[1] - c[0], c[2] - c[0]), normal);
    double a = glm::dot(glm::cross(c[2] - c[1], x - c[1]), normal) / whole;
    double b = glm::dot(glm::cross(c[0] - c[2], x - c[2]), normal) / whole;
    a = std::clamp(a, 0.0, 1.0), b = std::clamp(b, 0.0, 1.0 - a);
    return {a, b, 1 - a - b, 0};
  }
  // Newton's method on p(u, v) - x in the leaf's plane, from its centre.
  double u = 0.5, v = 0.5;
  for (int iteration = 0; iteration < 8; ++iteration) {
    const Vec3 r = (1 - u) * (1 - v) * c[0] + u * (1 - v) * c[1] + u * v * c[2] + (1 - u) * v * c[3] - x;
    const Vec3 du = (1 - v) * (c[1] - c[0]) + v * (c[2] - c[3]);
    const Vec3 dv = (1 - u) * (c[3] - c[0]) + u * (c[2] - c[1]);
    // Solve [du dv] (delta) = -r in the plane, by the normal equations of the 2 x 2 system.
    const double a = glm::dot(du, du), b = glm::dot(du, dv), d = glm::dot(dv, dv);
    const double det = a * d - b * b;
    if (!(det > 0)) break;
    const double ru = glm::dot(du, r), rv = glm::dot(dv, r);
    const double step_u = (d * ru - b * rv) / det, step_v = (a * rv - b * ru) / det;
    u = std::clamp(u - step_u, 0.0, 1.0), v = std::clamp(v - step_v, 0.0, 1.0);
    if (std::abs(step_u) + std::abs(step_v) < 1e-12) break;
  }
  return {(1 - u) * (1 - v), u * (1 - v), u * v, (1 - u) * v};
}

}  // namespace

Rgb FinalGather::at(int patch, const Vec3& point_on_outline) const { return evaluate(patch, point_on_outline, true); }

Rgb FinalGather::evaluate(int patch, const Vec3& point_on_outline, bool interpolate) const {
  const Patch& p = scene_.patches[patch];
  const Material& m = scene_.material_of(p);
  const Element& leaf = leaf_at(patch, point_on_outline);
  // A point on a patch's outline lies in the plane of the surface it meets, where Lambert's formula
  // gives 0: it is evaluated a hair inside its leaf, where the form factor has its limit.
  const Vec3 towards_centre = corner_mean(leaf.corners, leaf.corner_count) - point_on_outline;
  const double distance = glm::length(towards_centre);
  const Vec3 point = distance > 0 ? point_on_outline + std::min(0.5 * distance, 1e-6 * scene_.size()) / distance * towards_centre
                                  : point_on_outline;
  // A point of a partly buried leaf from which no ray meets the front of a surface (the floor under a
  // box standing on it) receives nothing: the leaf's light belongs to its uncovered part.
  if (leaf.uncovered < 1 && solved_.visibility) {
    std::uint64_t bits[3];
    std::memcpy(bits, &point, sizeof bits);
    SampleRng rng(mix_seed(leaf.key, bits[0] ^ mix_seed(bits[1], bits[2])));
    std::uint64_t cast = 0;
    const bool uncovered = point_is_uncovered(point, p.normal, *solved_.visibility, kBuriedTestRays, rng, cast);
    rays_.fetch_add(cast, std::memory_order_relaxed);
    if (!uncovered) return glm::max(m.emission, Rgb(0.0));
  }
  // A shaft holds the rays from its receiver's own points only: a probe off the surface traces as ever.
  const bool on_leaf = inside_margin(leaf, p.normal, point) >= 0 &&
                       std::abs(glm::dot(point - leaf.corners[0], p.normal)) <= kOnSurface * scene_.size();
  Rgb gathered = links_at(leaf, point, p.normal, on_leaf, false);
  if (interpolate && on_leaf) {
    // Links whose form factor alone varies are taken at the leaf's corners and interpolated: a lightmap
    // has many texels a leaf, and every link at every texel was most of a bake.
    // A vertex is its leaf's corner: weights a hair's breadth from it are dropped, not evaluated.
    std::array<double, 4> w = corner_weights(leaf, p.normal, point_on_outline);
    double kept = 0;
    for (int i = 0; i < leaf.corner_count; ++i) kept += w[i] = w[i] > kNegligibleWeight ? w[i] : 0.0;
    for (int i = 0; i < leaf.corner_count; ++i)
      if (w[i] > 0) gathered += (w[i] / kept) * corner_light(leaf, i);
  } else {
    gathered += links_at(leaf, point, p.normal, on_leaf, true);
  }
  // Point form factors are exact: the leaf's form-factor correction belongs to the remainder alone.
  const Rgb b = m.emission + m.reflectance * gathered + radiosity_at(remainder_, patch, point);
  return glm::max(b, Rgb(0.0));
}

}  // namespace penumbra

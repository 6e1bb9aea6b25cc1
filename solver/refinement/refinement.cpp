#include "solver/refinement/refinement.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <tuple>

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include "solver/errors.h"
#include "solver/math/geometry.h"
#include "solver/refinement/box_overlaps.h"
#include "solver/refinement/form_factor.h"
#include "solver/refinement/sampling.h"

namespace penumbra {
namespace {

constexpr int kMaxDepth = 24;           // below this an element is ~1e-7 of its patch's side
// Crossed receivers split for every source down to this many times the minimum area, not to it: the
// final gather resolves the contact per point, and the leaves beside it serve as sources. (Cornell box
// at Feps 0.01: 10 times, 778k links, faces within 0.71%, floor 0.68%; 1 time, 983k, 0.70%, 0.79%;
// 64 times, 624k, 1.18%.)
constexpr double kCrossedAreaFactor = 10;
constexpr int kWeightPoints = 16;       // receiver points for the penumbra weight
constexpr int kWeightRaysPerPoint = 16; // rays from each point to each emitter
constexpr std::uint64_t kIndependentStream = 0x1DE9E;  // seeds the second draw of an accepted link
constexpr int kParallelDepth = 6;       // element pairs above this summed depth split into parallel tasks
// The whole bake's bytes per patch, pair, element, link: 1.2-2.3x ru_maxrss on room938 and halls (docs/results.md, "Scale").
constexpr std::size_t kBytesPerPatch = 4096, kBytesPerPair = 64, kBytesPerElement = 512, kBytesPerLink = 160;
constexpr std::size_t kBytesFixed = kFixedBakeMib << 20;

bool in_front(const Patch& p, const Patch& of, double tolerance) {
  for (int i = 0; i < p.corner_count; ++i)
    if (glm::dot(p.corners[i] - of.corners[0], of.normal) > tolerance) return true;
  return false;
}

// The part of the emitter in front of x's tangent plane, and x in front of the emitter, can light x;
// beyond a tolerance, so that an emitter edge-on to x's plane lights it at no scale.
bool can_light(const Patch& emitter, const Vec3& x, const Vec3& n, double tolerance) {
  if (glm::dot(x - emitter.corners[0], emitter.normal) <= tolerance) return false;
  for (int i = 0; i < emitter.corner_count; ++i)
    if (glm::dot(emitter.corners[i] - x, n) > tolerance) return true;
  return false;
}

// Whether segment p0-p1 meets the convex polygon (crossing its plane inside it, or a corner touching it).
bool segment_meets_polygon(const Vec3& p0, const Vec3& p1, const Element& polygon, const Vec3& normal, double tolerance) {
  const double h0 = glm::dot(p0 - polygon.corners[0], normal), h1 = glm::dot(p1 - polygon.corners[0], normal);
  if ((h0 > tolerance && h1 > tolerance) || (h0 < -tolerance && h1 < -tolerance)) return false;
  const double t = std::abs(h0 - h1) > 0 ? std::clamp(h0 / (h0 - h1), 0.0, 1.0) : 0.0;
  const Vec3 x = p0 + t * (p1 - p0);
  for (int i = 0; i < polygon.corner_count; ++i) {
    const Vec3& a = polygon.corners[i];
    const Vec3& b = polygon.corners[(i + 1) % polygon.corner_count];
    if (glm::dot(glm::cross(b - a, x - a), normal) < -tolerance * glm::length(b - a)) return false;
  }
  return true;
}

Vec3 centroid(const Element& e) { return corner_mean(e.corners, e.corner_count); }
double bounding_radius(const Element& e, const Vec3& centre) { return penumbra::bounding_radius(e.corners, e.corner_count, centre); }

// Whether two elements touch or cross (within tolerance): there the kernel is unbounded, so no
// number of point samples bounds it.
bool elements_touch(const Element& a, const Vec3& na, const Element& b, const Vec3& nb, double tolerance) {
  const Vec3 ca = centroid(a), cb = centroid(b);
  if (glm::length(ca - cb) > bounding_radius(a, ca) + bounding_radius(b, cb) + tolerance) return false;
  for (int i = 0; i < a.corner_count; ++i)
    for (int j = 0; j < b.corner_count; ++j)
      if (segment_distance(a.corners[i], a.corners[(i + 1) % a.corner_count], b.corners[j],
                           b.corners[(j + 1) % b.corner_count]) <= tolerance)
        return true;
  for (int i = 0; i < a.corner_count; ++i)
    if (segment_meets_polygon(a.corners[i], a.corners[(i + 1) % a.corner_count], b, nb, tolerance)) return true;
  for (int j = 0; j < b.corner_count; ++j)
    if (segment_meets_polygon(b.corners[j], b.corners[(j + 1) % b.corner_count], a, na, tolerance)) return true;
  return false;
}

// Samples of visible_fraction x F(x -> other) / A_other over the points: Lambert's exact point-to-polygon
// form factor standing in for the kernel, bounded where the kernel is not (elements that touch).
KernelBounds point_form_factor_samples(const std::vector<Vec3>& points, const Vec3& normal, const Element& other,
                                       double visible_fraction) {
  KernelBounds k;
  k.k_min = HUGE_VAL;
  for (const Vec3& x : points) {
    const double value = visible_fraction * point_to_polygon_form_factor(x, normal, other.corners, other.corner_count) / other.area;
    k.k_max = std::max(k.k_max, value);
    k.k_min = std::min(k.k_min, value);
    k.k_mean += value / static_cast<double>(points.size());
  }
  return k;
}

// The stratified points of an accepted link's second draw, receiver's and source's, seeded by the pair.
std::pair<std::vector<std::pair<double, double>>, std::vector<std::pair<double, double>>> second_draw(const Element& r, const Element& s, int n) {
  SampleRng rng(mix_seed(mix_seed(std::min(r.key, s.key), std::max(r.key, s.key)), kIndependentStream));
  auto ruv = stratified_unit_square(n, rng);
  auto suv = stratified_unit_square(n, rng);
  return {std::move(ruv), std::move(suv)};
}

// Whether b reaches both in front of and behind the plane of a (normal na), beyond rounding.
bool straddles(const Element& a, const Vec3& na, const Element& b) {
  const double tolerance = 1e-9 * std::sqrt(std::max(a.area, b.area));
  bool in_front = false, behind = false;
  for (int i = 0; i < b.corner_count; ++i) {
    const double height = glm::dot(b.corners[i] - a.corners[0], na);
    in_front = in_front || height > tolerance;
    behind = behind || height < -tolerance;
  }
  return in_front && behind;
}

// Whether a is smaller than b beyond rounding. Equal elements (the two sides of M2, a floor quarter and
// a box side) must tie the same way at any scale, or the tree's shape would depend on the units.
bool clearly_smaller(const Element& a, const Element& b) { return a.area < b.area * (1 - 1e-9); }

}  // namespace

double effective_min_area(const Scene& scene, const SolverSettings& settings) {
  if (settings.min_area > 0) return settings.min_area;
  double total_area = 0;
  for (const Patch& p : scene.patches) total_area += p.area;
  return 1e-5 * total_area;
}

namespace {

// Patches p and q face each other and light can pass between them.
bool facing_pair(const Scene& scene, int p, int q, double tolerance) {
  if (!EffectPlan::light_passes_on(scene, p, q) && !EffectPlan::light_passes_on(scene, q, p)) return false;
  return in_front(scene.patches[q], scene.patches[p], tolerance) && in_front(scene.patches[p], scene.patches[q], tolerance);
}

// Every corner of the box lies on or behind the patch's plane: the patch neither sees nor lights what is inside.
bool box_behind(const Box& box, const Patch& patch, double tolerance) {
  for (int corner = 0; corner < 8; ++corner) {
    const Vec3 c((corner & 1) ? box.hi.x : box.lo.x, (corner & 2) ? box.hi.y : box.lo.y, (corner & 4) ? box.hi.z : box.lo.z);
    if (glm::dot(c - patch.corners[0], patch.normal) > tolerance) return false;
  }
  return true;
}

}  // namespace

std::vector<std::pair<int, int>> initial_pairs(const Scene& scene, std::size_t max_pairs) {
  const double tolerance = 1e-9 * scene.size();
  std::vector<std::pair<int, int>> pairs;
  const int n = static_cast<int>(scene.patches.size());
  for (int p = 0; p < n; ++p)
    for (int q = p + 1; q < n; ++q) {
      if (pairs.size() > max_pairs) return pairs;
      if (facing_pair(scene, p, q, tolerance)) pairs.emplace_back(p, q);
    }
  return pairs;
}

struct Refiner::Verdicts {
  OracleVerdict forward{0, 0};   // receiver <- source
  OracleVerdict backward{0, 0};  // source <- receiver
  bool forward_carries = false, backward_carries = false;
  double visible_fraction = 1;
  double forward_variation = 0, backward_variation = 0;  // (k_max - k_min) x source area, each direction
  std::vector<Vec3> receiver_points, source_points;
  double worst() const {
    return std::max(forward_carries ? forward.bound : 0.0, backward_carries ? backward.bound : 0.0);
  }
};

Refiner::Refiner(Hierarchy& hierarchy, const EffectPlan& plan, const RefinementOracle& oracle,
                 const SolverSettings& settings, const VisibilityOracle* visibility,
                 ProgressObserver* progress, RefinementBudget budget, const ClusterTree* clusters)
    : hierarchy_(hierarchy),
      scene_(hierarchy.scene()),
      plan_(plan),
      oracle_(oracle),
      settings_(settings),
      visibility_(visibility),
      progress_(progress),
      budget_(budget),
      culls_shafts_(visibility && settings.shaft_culling == ShaftCulling::on),
      clusters_(clusters) {
  min_area_ = effective_min_area(scene_, settings);
  touch_tolerance_ = 1e-7 * scene_.size();
  // Corners that touch agree to rounding; rays resolve no finer than single precision, ~1e-7 of the scene.
  shaft_tolerance_ = 1e-9 * scene_.size();
  if (culls_shafts_ && !clusters_) own_shaft_index_ = std::make_unique<ClusterTree>(scene_);
  if (culls_shafts_) shaft_index_ = clusters_ ? clusters_ : own_shaft_index_.get();
  weight_emitter_traced_.assign(scene_.patches.size(), 0);
  weight_occluder_.assign(scene_.patches.size(), 0);
  // Crossing matters only for what rays can see; without visibility no receiver is ever cut.
  touching_patches_.resize(scene_.patches.size());
  if (visibility_) {
    // Only patches whose bounding spheres, widened by the tolerance, meet can touch (elements_touch's own
    // first test): boxes around those spheres, wider still against rounding, are searched on a grid.
    std::vector<Box> spheres(hierarchy.patch_count());
    for (int p = 0; p < hierarchy.patch_count(); ++p) {
      const Vec3 centre = centroid(hierarchy.root(p));
      const double reach = bounding_radius(hierarchy.root(p), centre) + touch_tolerance_;
      spheres[p] = {centre - Vec3(reach), centre + Vec3(reach)};
    }
    const std::vector<std::pair<int, int>> candidates = overlapping_boxes(spheres);
    std::vector<char> touch(candidates.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, candidates.size(), 256), [&](const auto& range) {
      for (std::size_t i = range.begin(); i != range.end(); ++i) {
        const auto [p, q] = candidates[i];
        touch[i] = elements_touch(hierarchy.root(p), scene_.patches[p].normal, hierarchy.root(q),
                                  scene_.patches[q].normal, touch_tolerance_);
      }
    });
    for (std::size_t i = 0; i < candidates.size(); ++i)
      if (touch[i]) {
        touching_patches_[candidates[i].first].push_back(candidates[i].second);
        touching_patches_[candidates[i].second].push_back(candidates[i].first);
      }
    for (std::vector<int>& touching : touching_patches_) std::sort(touching.begin(), touching.end());
  }
  for (std::size_t i = 0; i < scene_.patches.size(); ++i)
    if (scene_.material_of(scene_.patches[i]).is_emitter()) emitters_.push_back(static_cast<int>(i));
  element_count_ = static_cast<std::size_t>(hierarchy.patch_count());
}

std::size_t estimated_bake_bytes(std::size_t patches, std::size_t pairs, std::size_t elements, std::size_t links) {
  return kBytesFixed + patches * kBytesPerPatch + pairs * kBytesPerPair + elements * kBytesPerElement + links * kBytesPerLink;
}

bool Refiner::over_memory_budget() const {
  return budget_.max_bytes && estimated_bake_bytes(scene_.patches.size(), pair_count_, element_count_.load(),
                                                   link_count_.load()) > budget_.max_bytes;
}

void Refiner::count_link() {
  const std::size_t links = ++link_count_;
  if (budget_.max_links && links > budget_.max_links) throw BudgetExceeded{};
  if (over_memory_budget()) throw BudgetExceeded{true};
  // A single pair can refine for seconds: look for Ctrl-C along the way, not only between pairs.
  if (links % 4096 == 0 && progress_ && progress_->cancelled()) throw Interrupted();
}

void Refiner::count_split() {
  element_count_ += 4;
  if (over_memory_budget()) throw BudgetExceeded{true};
}

// An element split since the last solve has no index yet: its radiosity is its nearest solved ancestor's.
double Refiner::brightness_of(const Element& e) const {
  const Element* solved = &e;
  while (solved->parent && solved->index < 0) solved = solved->parent;
  if (element_brightness_ && solved->index >= 0 && solved->index < static_cast<int>(element_brightness_->size()))
    return (*element_brightness_)[solved->index];
  return patch_brightness_.empty() ? 0.0 : patch_brightness_[e.patch];
}

std::size_t Refiner::weight_emitters_traced() const {
  return static_cast<std::size_t>(std::count(weight_emitter_traced_.begin(), weight_emitter_traced_.end(), 1));
}

std::size_t Refiner::weight_occluders() const {
  return static_cast<std::size_t>(std::count(weight_occluder_.begin(), weight_occluder_.end(), 1));
}

ShaftSearch Refiner::search_shaft_between(const Element& a, const Element& b, const ShaftSearch* parent) const {
  if (parent && parent->nodes.empty()) return {};
  const Shaft shaft(a.corners, a.corner_count, scene_.patches[a.patch].normal, b.corners, b.corner_count,
                    scene_.patches[b.patch].normal, visibility_->lift(), shaft_tolerance_);
  return search_shaft(shaft, *shaft_index_, scene_, parent);
}

// Whether the emitter's shaft to e holds no patch, so that its weight rays would all arrive; the patch
// found in it is recorded for the effects line.
bool Refiner::sees_emitter_whole(const Element& e, int emitter) {
  int found = -1;
  if (culls_shafts_) {
    const ShaftSearch search = search_shaft_between(e, hierarchy_.root(emitter), nullptr);
    if (search.nodes.empty()) return true;
    found = search.found;
  }
  const std::lock_guard<std::mutex> lock(weight_stats_mutex_);
  weight_emitter_traced_[emitter] = 1;
  if (found >= 0) weight_occluder_[found] = 1;
  return false;
}

// W-bar over the element (NOTES.md): W(x) = T Vx (1 - Vx) + 1, the maximum over emitters, bounded
// over the element by its sampled maximum, or by 1 + T/4 where sampled Vx lie on both sides of 1/2.
double Refiner::weight_bound(Element& e) {
  if (!plan_.weight_penumbrae) return 1;
  std::call_once(e.weight_once, [&] {
    const Vec3 n = scene_.patches[e.patch].normal;
    SampleRng rng(mix_seed(e.key, 0x5EED));
    const auto points = stratified_unit_square(kWeightPoints, rng);
    double bound = 1;
    bool traced = false;
    const Vec3 centre = centroid(e);
    const double radius = bounding_radius(e, centre);
    for (int emitter : emitters_) {
      if (emitter == e.patch) continue;
      // An emitter of which no point of e sees more than Feps casts no penumbra worth refining for
      // (it would be a cluster link); without this every element would trace rays to every lamp of a hall.
      const Patch& light = scene_.patches[emitter];
      const Vec3 light_centre = light.centroid();
      const double gap = glm::length(light_centre - centre) - radius - penumbra::bounding_radius(light.corners, light.corner_count, light_centre);
      if (gap > 0 && light.area / (M_PI * gap * gap) <= settings_.eps) continue;
      bool below_half = false, above_half = false;
      int whole = -1;  // whether the emitter's shaft to e is empty, found at the first point it can light
      for (const auto& [u, v] : points) {
        const Vec3 x = e.point(u, v);
        if (!can_light(light, x, n, touch_tolerance_)) continue;
        if (whole < 0) whole = sees_emitter_whole(e, emitter);
        const auto targets_uv = stratified_unit_square(kWeightRaysPerPoint, rng);
        Vec3 to[kWeightRaysPerPoint];
        bool visible[kWeightRaysPerPoint];
        for (int k = 0; k < kWeightRaysPerPoint; ++k) {
          const auto [a, b] = targets_uv[k];
          to[k] = polygon_point(light.corners, light.corner_count, a, b);
          visible[k] = true;
        }
        if (!whole) {
          visibility_->visible(x, n, to, light.normal, kWeightRaysPerPoint, visible);
          rays_ += kWeightRaysPerPoint;
          traced = true;
        }
        const double vx = std::count(visible, visible + kWeightRaysPerPoint, true) /
                          static_cast<double>(kWeightRaysPerPoint);
        bound = std::max(bound, settings_.T * vx * (1 - vx) + 1);
        (vx < 0.5 ? below_half : above_half) = true;
      }
      if (below_half && above_half) bound = std::max(bound, 1 + settings_.T / 4);
    }
    if (traced) ++weight_elements_traced_;
    e.weight_bound = bound;
  });
  return e.weight_bound;
}

// Crossed: another patch meets the element away from its outline. The element shrunk toward its
// centroid still touches such a patch; a wall that merely shares an edge no longer does.
bool Refiner::is_crossed(Element& e) {
  std::call_once(e.crossed_once, [&] {
    Element inner;
    inner.corner_count = e.corner_count;
    const Vec3 centre = centroid(e);
    const double margin = 100 * touch_tolerance_;
    for (int i = 0; i < e.corner_count; ++i) {
      const Vec3 to_centre = centre - e.corners[i];
      const double length = glm::length(to_centre);
      inner.corners[i] = length > 2 * margin ? e.corners[i] + margin / length * to_centre : centre;
    }
    const Vec3& n = scene_.patches[e.patch].normal;
    for (int q : touching_patches_[e.patch]) {
      // A face in the element's own plane (a duplicate, an overlap) hides nothing from it.
      const Patch& other = scene_.patches[q];
      bool coplanar = std::abs(glm::dot(other.normal, n)) > 1 - 1e-9;
      for (int i = 0; coplanar && i < other.corner_count; ++i)
        coplanar = std::abs(glm::dot(other.corners[i] - e.corners[0], n)) <= touch_tolerance_;
      if (coplanar) continue;
      if (elements_touch(inner, n, hierarchy_.root(q), other.normal, touch_tolerance_)) {
        e.crossed = true;
        break;
      }
    }
  });
  return e.crossed;
}

// Samples only estimate the kernel's range. Seen from the centre c of `from`, the exact mean of the
// unoccluded kernel over `to` is F(c -> to) / A_to (Lambert); the samples' mean from c and that exact
// mean both lie between the kernel's extremes, so their difference is a range the kernel must have.
// It exceeds the sampled range where the samples miss a peak: a large surface close by, or an
// emitter seen through a small opening. The view holds what costs no more than the samples.
struct Refiner::CentreView {
  Vec3 centre{0.0};
  bool in_front = false;     // Lambert's formula sees a polygon from either side; the kernel is 0 behind it
  double sampled_mean = 0;
  double exact_mean_bound = 0;  // F <= 1 and F <= A_to / (pi d^2), d the distance to to's bounding sphere
  // The largest range the exact mean could reveal: |exact - sampled| <= max(exact, sampled).
  double possible_range() const { return in_front ? std::max(exact_mean_bound, sampled_mean) : 0.0; }
};

Refiner::CentreView Refiner::view_from_centre(const Element& from, const Vec3& from_normal, const Element& to,
                                              const Vec3& to_normal, const std::vector<Vec3>& to_points) const {
  CentreView view;
  view.centre = centroid(from);
  view.in_front = glm::dot(view.centre - to.corners[0], to_normal) > 0;
  if (!view.in_front) return view;
  double sampled_sum = 0;
  for (const Vec3& y : to_points) sampled_sum += form_factor_kernel(view.centre, from_normal, y, to_normal);
  view.sampled_mean = sampled_sum / static_cast<double>(to_points.size());
  const Vec3 to_centre = centroid(to);
  const double distance = glm::length(view.centre - to_centre) - bounding_radius(to, to_centre);
  view.exact_mean_bound = 1 / to.area;
  if (distance > 0) view.exact_mean_bound = std::min(view.exact_mean_bound, 1 / (M_PI * distance * distance));
  return view;
}

double Refiner::unsampled_kernel_range(const CentreView& view, const Vec3& from_normal, const Element& to) const {
  if (!view.in_front) return 0.0;
  const double exact_mean = point_to_polygon_form_factor(view.centre, from_normal, to.corners, to.corner_count) / to.area;
  return std::abs(exact_mean - view.sampled_mean);
}

Refiner::Verdicts Refiner::evaluate(Element& r, Element& s, bool touching, bool unoccluded) {
  const int n = settings_.samples;
  const Patch& pr = scene_.patches[r.patch];
  const Patch& ps = scene_.patches[s.patch];
  SampleRng rng(mix_seed(std::min(r.key, s.key), std::max(r.key, s.key)));
  const auto ruv = stratified_unit_square(n, rng);
  const auto suv = stratified_unit_square(n, rng);
  Verdicts v;
  v.forward_carries = EffectPlan::light_passes_on(scene_, r.patch, s.patch);
  v.backward_carries = EffectPlan::light_passes_on(scene_, s.patch, r.patch);
  v.receiver_points.resize(n);
  v.source_points.resize(n);
  for (int i = 0; i < n; ++i) {
    v.receiver_points[i] = r.point(ruv[i].first, ruv[i].second);
    v.source_points[i] = s.point(suv[i].first, suv[i].second);
  }
  std::vector<char> visible(n, 1);
  if (visibility_ && !unoccluded) {
    for (int start = 0; start < n; start += 16) {
      const int count = std::min(16, n - start);
      bool batch[16];
      visibility_->visible(&v.receiver_points[start], pr.normal, &v.source_points[start], ps.normal, count, batch);
      for (int i = 0; i < count; ++i) visible[start + i] = batch[i];
    }
    rays_ += n;
  }
  int seen = 0;
  for (int i = 0; i < n; ++i) seen += visible[i];
  v.visible_fraction = static_cast<double>(seen) / n;
  // One direction of the link: `to` gathers from `from`.
  const auto judge = [&](Element& to, const Patch& to_patch, Element& from, KernelBounds bounds) {
    bounds.source_area = from.area;
    const bool weighted = oracle_.weighted() && (settings_.weighted_links == WeightedLinks::all ||
                                                 scene_.material_of(scene_.patches[from.patch]).is_emitter());
    bounds.receiver_weight = weighted ? weight_bound(to) : 1;
    bounds.source_brightness = brightness_of(from);
    bounds.receiver_reflectance = max_channel(scene_.material_of(to_patch).reflectance);
    OracleVerdict verdict = oracle_.judge(bounds);
    if (settings_.transport != Transport::midpoint) verdict.form_factor = bounds.k_mean * bounds.source_area;
    return verdict;
  };
  const auto record = [&](KernelBounds forward, KernelBounds backward) {
    if (v.forward_carries) {
      v.forward = judge(r, pr, s, forward);
      v.forward_variation = (forward.k_max - forward.k_min) * s.area;
    }
    if (v.backward_carries) {
      v.backward = judge(s, ps, r, backward);
      v.backward_variation = (backward.k_max - backward.k_min) * r.area;
    }
  };
  if (touching) {
    // Where elements touch the kernel is unbounded, so no number of its point samples bounds it. The
    // exact point-to-polygon form factor F(x -> other)/A_other is bounded: its samples, scaled by the
    // visible fraction, stand in for the kernel's.
    const auto point_kernel = [&](const std::vector<Vec3>& points, const Vec3& normal, const Element& other) {
      KernelBounds k = point_form_factor_samples(points, normal, other, v.visible_fraction);
      if (settings_.lower_bound == LowerBound::zero) k.k_min = 0;
      return k;
    };
    record(point_kernel(v.receiver_points, pr.normal, s), point_kernel(v.source_points, ps.normal, r));
    // Touching pairs are alike at every scale, so a bound on F alone never falls with depth. What their
    // error costs is its share of the receiving patch: the bound is weighted by the element's area share
    // (the final gather then evaluates these links exactly at each point).
    v.forward.bound *= r.area / hierarchy_.root(r.patch).area;
    v.backward.bound *= s.area / hierarchy_.root(s.patch).area;
    return v;
  }
  KernelBounds bounds;
  bounds.k_min = HUGE_VAL;
  for (int i = 0; i < n; ++i) {
    const double k = visible[i] ? form_factor_kernel(v.receiver_points[i], pr.normal, v.source_points[i], ps.normal) : 0.0;
    bounds.k_max = std::max(bounds.k_max, k);
    bounds.k_min = std::min(bounds.k_min, k);
    bounds.k_mean += k / n;
  }
  if (settings_.lower_bound == LowerBound::zero) bounds.k_min = 0;
  // The kernel is symmetric, so the samples serve both directions.
  record(bounds, bounds);
  // A range found from either side holds for both directions. It widens the bound only; the estimate
  // stays the samples', so samples that all saw a blocker still carry nothing. Only a link about to be
  // accepted needs it (a wider bound cannot undo a split), and only where the largest range it could
  // find would reject the link: Lambert's formula is evaluated only then.
  if (v.worst() > settings_.eps) return v;
  const CentreView from_r = view_from_centre(r, pr.normal, s, ps.normal, v.source_points);
  const CentreView from_s = view_from_centre(s, ps.normal, r, pr.normal, v.receiver_points);
  const auto widened = [&](double range) {
    KernelBounds wide = bounds;
    wide.k_max = bounds.k_min + range;
    return wide;
  };
  const auto widened_worst = [&](double range) {
    const KernelBounds wide = widened(range);
    return std::max(v.forward_carries ? judge(r, pr, s, wide).bound : 0.0, v.backward_carries ? judge(s, ps, r, wide).bound : 0.0);
  };
  const double sampled_range = bounds.k_max - bounds.k_min;
  const double possible = std::max(from_r.possible_range(), from_s.possible_range());
  if (possible <= sampled_range || widened_worst(possible) <= settings_.eps) return v;
  const double range = std::max(unsampled_kernel_range(from_r, pr.normal, s), unsampled_kernel_range(from_s, ps.normal, r));
  if (range <= sampled_range) return v;
  // The estimate stays the samples'; only bounds and variations widen.
  const double forward_estimate = v.forward.form_factor, backward_estimate = v.backward.form_factor;
  record(widened(range), widened(range));
  v.forward.form_factor = forward_estimate;
  v.backward.form_factor = backward_estimate;
  return v;
}

// What an accepted link carries, from samples drawn afresh: the samples that decided to accept it are
// the ones whose range happened to be small, and their mean is biased low (most of all where the kernel
// is peaked, as between neighbours), while a second draw is not. Each ray joins a fresh receiver point
// to a fresh source point; peaked pairs (touching, or too small to resolve) weigh each point by
// Lambert's exact form factor to the other element, the others by the kernel.
Refiner::Estimate Refiner::independent_estimate(const Element& r, const Element& s, bool peaked, bool unoccluded) {
  const int n = settings_.samples;
  const Patch& pr = scene_.patches[r.patch];
  const Patch& ps = scene_.patches[s.patch];
  const auto [ruv, suv] = second_draw(r, s, n);
  Estimate e;
  int seen = 0;
  for (int start = 0; start < n; start += 16) {
    const int count = std::min(16, n - start);
    Vec3 x[16], y[16];
    bool visible[16];
    for (int i = 0; i < count; ++i) {
      x[i] = r.point(ruv[start + i].first, ruv[start + i].second);
      y[i] = s.point(suv[start + i].first, suv[start + i].second);
      visible[i] = true;
    }
    if (visibility_ && !unoccluded) {
      visibility_->visible(x, pr.normal, y, ps.normal, count, visible);
      rays_ += count;
    }
    for (int i = 0; i < count; ++i) {
      if (!visible[i]) continue;
      ++seen;
      if (peaked) {
        // Lambert's formula sees a polygon from either side; the kernel is 0 behind it.
        if (glm::dot(x[i] - s.corners[0], ps.normal) > 0) e.forward += point_to_polygon_form_factor(x[i], pr.normal, s.corners, s.corner_count);
        if (glm::dot(y[i] - r.corners[0], pr.normal) > 0) e.backward += point_to_polygon_form_factor(y[i], ps.normal, r.corners, r.corner_count);
      } else {
        const double k = form_factor_kernel(x[i], pr.normal, y[i], ps.normal);
        e.forward += k * s.area;
        e.backward += k * r.area;
      }
    }
  }
  e.forward /= n;
  e.backward /= n;
  e.visible_fraction = static_cast<double>(seen) / n;
  return e;
}

// Where one element reaches behind the other's plane, its samples land mostly where the other neither
// sees nor lights it, and a bright sliver in front (the corner of a wall beside a box's face) can go
// unseen by all of them, the link then carrying nothing. Each direction instead takes Lambert's formula
// at the receiver's points, which clips the source to each point's horizon, times the share of rays
// that arrive from them at points of the source's part in front of the receiver.
Refiner::Estimate Refiner::straddling_estimate(const Element& r, const Element& s, bool unoccluded) {
  const int n = settings_.samples;
  const Patch& pr = scene_.patches[r.patch];
  const Patch& ps = scene_.patches[s.patch];
  const auto [ruv, suv] = second_draw(r, s, n);
  const auto front_of = [](const Element& e, const Element& other, const Vec3& other_normal) {
    return ConvexPolygonSampler(clip_polygon_to_half_space({e.corners.begin(), e.corners.begin() + e.corner_count},
                                                           other.corners[0], other_normal));
  };
  // One direction: `to` gathers from `from`, whose part in front of `to` is from_front.
  const auto direction = [&](const Element& to, const Patch& to_patch, const std::vector<std::pair<double, double>>& to_uv,
                             const Element& from, const Patch& from_patch, const std::vector<std::pair<double, double>>& from_uv,
                             double& visible_fraction) {
    const bool cast_rays = visibility_ && !unoccluded;
    const ConvexPolygonSampler from_front = cast_rays ? front_of(from, to, to_patch.normal) : ConvexPolygonSampler({});
    double lambert = 0;
    int cast = 0, arrived = 0;
    Vec3 x[16], y[16];
    bool visible[16];
    int batch = 0;
    const auto trace = [&] {
      if (batch == 0) return;
      visibility_->visible(x, to_patch.normal, y, from_patch.normal, batch, visible);
      rays_ += batch;
      cast += batch;
      arrived += static_cast<int>(std::count(visible, visible + batch, true));
      batch = 0;
    };
    for (int i = 0; i < n; ++i) {
      const Vec3 point = to.point(to_uv[i].first, to_uv[i].second);
      if (glm::dot(point - from.corners[0], from_patch.normal) <= 0) continue;  // behind the source: nothing arrives
      lambert += point_to_polygon_form_factor(point, to_patch.normal, from.corners, from.corner_count);
      if (!cast_rays || from_front.empty()) continue;
      x[batch] = point;
      y[batch] = from_front.at(from_uv[i].first, from_uv[i].second);
      if (++batch == 16) trace();
    }
    trace();
    visible_fraction = cast > 0 ? static_cast<double>(arrived) / cast : 1.0;
    return lambert / n * visible_fraction;
  };
  Estimate e;
  double forward_visible = 1, backward_visible = 1;
  e.forward = direction(r, pr, ruv, s, ps, suv, forward_visible);
  e.backward = direction(s, ps, suv, r, pr, ruv, backward_visible);
  e.visible_fraction = 0.5 * (forward_visible + backward_visible);
  return e;
}

void Refiner::refine(Element& r, Element& s, std::vector<Link>& out, bool may_touch, const ShaftSearch* parent) {
  const Vec3& nr = scene_.patches[r.patch].normal;
  const Vec3& ns = scene_.patches[s.patch].normal;
  const bool touching = may_touch && elements_touch(r, nr, s, ns, touch_tolerance_);
  const bool r_splittable = r.area > min_area_ && r.depth < kMaxDepth;
  const bool s_splittable = s.area > min_area_ && s.depth < kMaxDepth;
  const bool r_cuttable = r.area > kCrossedAreaFactor * min_area_ && r.depth < kMaxDepth;
  const bool s_cuttable = s.area > kCrossedAreaFactor * min_area_ && s.depth < kMaxDepth;
  // A pair searched from the root that neither element can split would pay a whole search (most often a
  // long one, across the scene) to spare one link's rays: it is traced.
  const bool searched = culls_shafts_ && (parent || r_splittable || s_splittable);
  const ShaftSearch shaft_search = searched ? search_shaft_between(r, s, parent) : ShaftSearch{};
  const bool unoccluded = !visibility_ || (searched && shaft_search.nodes.empty());
  const Verdicts v = evaluate(r, s, touching, unoccluded);
  // Where a surface cuts through a receiver, light may reach one side of the cut and not the other,
  // which samples cannot tell: such a receiver is split down to kCrossedAreaFactor times the minimum
  // area (the source need not be), lest light leak under a box or into a table leg.
  const bool r_cut = visibility_ && v.forward_carries && r_cuttable && is_crossed(r);
  const bool s_cut = visibility_ && v.backward_carries && s_cuttable && is_crossed(s);
  const bool resolved = v.worst() <= settings_.eps;
  Element* split = nullptr;
  if (!resolved && (r_splittable || s_splittable))
    split = (r_splittable && (!s_splittable || !clearly_smaller(r, s))) ? &r : &s;
  else if (r_cut || s_cut)
    split = r_cut && (!s_cut || !clearly_smaller(r, s)) ? &r : &s;
  if (split) {
    // Two tasks may split the same element at once: only the one whose call created the children counts them.
    if (split->split()) count_split();
    const auto refine_child = [&](int c, std::vector<Link>& links) {
      const ShaftSearch* searched_above = culls_shafts_ ? &shaft_search : nullptr;
      if (split == &r)
        refine(*split->children[c], s, links, touching, searched_above);
      else
        refine(r, *split->children[c], links, touching, searched_above);
    };
    if (r.depth + s.depth >= kParallelDepth) {
      for (int c = 0; c < 4; ++c) refine_child(c, out);
      return;
    }
    // Near the top of a pair the four children refine as tasks of their own (one pair, the light and
    // the floor, can hold most of a scene's links); their links are appended in child order.
    std::array<std::vector<Link>, 4> child_links;
    tbb::parallel_for(0, 4, [&](int c) {
      enable_flush_to_zero();
      refine_child(c, child_links[c]);
    });
    for (const auto& links : child_links) out.insert(out.end(), links.begin(), links.end());
    return;
  }
  double forward = v.forward_carries ? v.forward.form_factor : 0.0;
  double backward = v.backward_carries ? v.backward.form_factor : 0.0;
  double visible_fraction = v.visible_fraction;
  if (settings_.transport == Transport::independent) {
    // A pair one of which reaches behind the other's plane takes its form factors from
    // straddling_estimate; its visible fraction is averaged with the judging samples' like every link's
    // (the fresh one alone put the short block's face toward the open front 1.3-1.5% bright, seeds 0-4).
    const bool straddling = !touching && (straddles(r, nr, s) || straddles(s, ns, r));
    const Estimate fresh = straddling ? straddling_estimate(r, s, unoccluded) : independent_estimate(r, s, touching || !resolved, unoccluded);
    forward = v.forward_carries ? fresh.forward : 0.0;
    backward = v.backward_carries ? fresh.backward : 0.0;
    visible_fraction = 0.5 * (visible_fraction + fresh.visible_fraction);
  } else if (!touching && !resolved) {
    // Too small to split and still unresolved: Lambert's exact point-to-polygon form factor at the
    // samples, scaled by their visible fraction, as touching elements carry (no sample can miss the peak).
    if (v.forward_carries) forward = point_form_factor_samples(v.receiver_points, nr, s, v.visible_fraction).k_mean * s.area;
    if (v.backward_carries) backward = point_form_factor_samples(v.source_points, ns, r, v.visible_fraction).k_mean * r.area;
  }
  // A link to an emitter that carries nothing (every ray of the draw that set it met a blocker) is kept
  // for the final gather, which traces rays from each point: points beside a box standing on the
  // receiver see the emitter that every sample missed.
  const auto is_emitter = [&](const Element& e) { return scene_.material_of(scene_.patches[e.patch]).is_emitter(); };
  const bool kept_for_gather = visibility_ && settings_.reconstruction == Reconstruction::gather &&
                               ((v.forward_carries && is_emitter(s)) || (v.backward_carries && is_emitter(r)));
  if (forward <= 0 && backward <= 0 && !kept_for_gather) return;
  count_link();
  out.push_back({&r, &s, static_cast<float>(std::clamp(forward, 0.0, 1.0)), static_cast<float>(std::clamp(backward, 0.0, 1.0)),
                 static_cast<float>(visible_fraction), static_cast<float>(v.forward_variation),
                 static_cast<float>(v.backward_variation), unoccluded});
}

std::vector<Link> Refiner::refine_all(const std::vector<double>& patch_brightness) {
  patch_brightness_ = patch_brightness;
  element_brightness_ = nullptr;
  // Refining coarser cannot reduce the pairs, and each makes a link unless every ray between them is
  // blocked: a scene whose pairs and their links exceed the budget stops here, before they are all listed.
  const std::size_t patches = scene_.patches.size();
  const std::size_t without_pairs = estimated_bake_bytes(patches, 0, element_count_.load(), 0);
  if (budget_.max_bytes && budget_.max_bytes <= without_pairs)
    throw MemoryBudgetError(fmt::format(
        "the scene's {} patches alone need {} MiB with the process's own {} MiB, more than the memory budget of {} MiB "
        "(--memory-budget)",
        patches, (without_pairs + (1 << 20) - 1) >> 20, kFixedBakeMib, budget_.max_bytes >> 20));
  const std::size_t max_pairs =
      budget_.max_bytes ? (budget_.max_bytes - without_pairs) / (kBytesPerPair + kBytesPerLink) : SIZE_MAX;
  cluster_links_.clear();
  std::vector<std::pair<Element*, Element*>> pairs;
  if (clusters_ && clusters_->nodes().size() > 1) {
    const std::vector<ClusterNode>& nodes = clusters_->nodes();
    node_emits_.assign(nodes.size(), 0);
    node_crossed_.assign(nodes.size(), 0);
    for (std::size_t n = nodes.size(); n-- > 0;) {
      if (nodes[n].is_leaf()) {
        const int p = clusters_->patches()[nodes[n].first];
        node_emits_[n] = scene_.material_of(scene_.patches[p]).is_emitter();
        node_crossed_[n] = visibility_ && is_crossed(hierarchy_.root(p));
        continue;
      }
      for (int child : nodes[n].children) {
        node_emits_[n] |= node_emits_[child];
        node_crossed_[n] |= node_crossed_[child];
      }
    }
    descend(end_of_node(ClusterTree::kRoot), end_of_node(ClusterTree::kRoot), pairs, max_pairs);
    // In the patches' order, as without clusters: the same pairs refine to the same links in the same order.
    std::sort(pairs.begin(), pairs.end(), [](const auto& a, const auto& b) {
      return std::tie(a.first->patch, a.second->patch, a.first->key, a.second->key) <
             std::tie(b.first->patch, b.second->patch, b.first->key, b.second->key);
    });
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cluster_links_.size(), 64), [&](const auto& range) {
      enable_flush_to_zero();
      for (std::size_t i = range.begin(); i != range.end(); ++i)
        cluster_links_[i].visible_fraction = cluster_visible_fraction(cluster_links_[i]);
    });
    // Links that every ray saw blocked carry nothing.
    cluster_links_.erase(std::remove_if(cluster_links_.begin(), cluster_links_.end(),
                                        [](const ClusterLink& l) { return !(l.visible_fraction > 0); }),
                         cluster_links_.end());
  } else {
    for (const auto& [p, q] : initial_pairs(scene_, max_pairs)) pairs.emplace_back(&hierarchy_.root(p), &hierarchy_.root(q));
  }
  if (pairs.size() + cluster_links_.size() > max_pairs)
    throw MemoryBudgetError(fmt::format(
        "{} patches make more than {} facing pairs and cluster links: with a link each, they need more than the memory budget of {} MiB "
        "(--memory-budget) before any subdivision",
        patches, max_pairs, budget_.max_bytes >> 20));
  pair_count_ = pairs.size() + cluster_links_.size();
  std::vector<std::vector<Link>> per_pair(pairs.size());
  PhaseCounter counter(progress_, "refine", pairs.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, pairs.size(), 1), [&](const auto& range) {
    enable_flush_to_zero();
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      refine(*pairs[i].first, *pairs[i].second, per_pair[i], true, nullptr);
      // A list grown by doubling holds up to twice its links: each is held exactly until all are joined.
      per_pair[i].shrink_to_fit();
      counter.add(1);
    }
  });
  std::size_t total = 0;
  for (const auto& links : per_pair) total += links.size();
  std::vector<Link> links;
  links.reserve(total);
  for (auto& batch : per_pair) {
    links.insert(links.end(), batch.begin(), batch.end());
    std::vector<Link>().swap(batch);
  }
  return links;
}

LinkEnd Refiner::end_of_node(int node) {
  const ClusterNode& n = clusters_->node(node);
  if (n.is_leaf()) return {-1, &hierarchy_.root(clusters_->patches()[n.first])};
  return {node, nullptr};
}

namespace {

// What the descent needs of an end: a bounding sphere and box, its area, and its plane if it has one.
struct EndShape {
  Vec3 centre{0.0};
  double radius = 0, area = 0;
  Box box;
  const Patch* plane = nullptr;
};

EndShape shape_of(const LinkEnd& end, const ClusterTree& tree, const Scene& scene) {
  EndShape shape;
  if (end.element) {
    const Element& e = *end.element;
    shape.centre = centroid(e);
    shape.radius = bounding_radius(e, shape.centre);
    shape.area = e.area;
    shape.box = {e.corners[0], e.corners[0]};
    for (int i = 1; i < e.corner_count; ++i) {
      shape.box.lo = glm::min(shape.box.lo, e.corners[i]);
      shape.box.hi = glm::max(shape.box.hi, e.corners[i]);
    }
    shape.plane = &scene.patches[e.patch];
    return shape;
  }
  const ClusterNode& n = tree.node(end.node);
  shape.centre = n.centre;
  shape.radius = n.radius;
  shape.area = n.area;
  shape.box = n.box;
  return shape;
}

}  // namespace

void Refiner::descend(const LinkEnd& x, const LinkEnd& y, std::vector<std::pair<Element*, Element*>>& pairs,
                      std::size_t max_pairs) {
  if (pairs.size() + cluster_links_.size() > max_pairs) return;
  const ClusterTree& tree = *clusters_;
  if (x.node >= 0 && x.node == y.node) {
    const ClusterNode& n = tree.node(x.node);
    const LinkEnd c0 = end_of_node(n.children[0]), c1 = end_of_node(n.children[1]);
    descend(c0, c0, pairs, max_pairs);
    descend(c1, c1, pairs, max_pairs);
    descend(c0, c1, pairs, max_pairs);
    return;
  }
  const double tolerance = 1e-9 * scene_.size();
  if (x.element && y.element) {
    Element* r = x.element->patch < y.element->patch ? x.element : y.element;
    Element* s = r == x.element ? y.element : x.element;
    if (facing_pair(scene_, r->patch, s->patch, tolerance)) pairs.emplace_back(r, s);
    return;
  }
  const EndShape sx = shape_of(x, tree, scene_), sy = shape_of(y, tree, scene_);
  // A surface neither sees nor lights what lies wholly behind its plane.
  if (sx.plane && box_behind(sy.box, *sx.plane, tolerance)) return;
  if (sy.plane && box_behind(sx.box, *sy.plane, tolerance)) return;
  // No point of one end can see more than A/(pi d^2) of the other, d the gap between their spheres:
  // where that is at most Feps both ways, so is what the link's approximation can get wrong.
  const double gap = glm::length(sx.centre - sy.centre) - sx.radius - sy.radius;
  // A cluster link spreads its light evenly over what a surface cut by another can see and what it
  // cannot: an emitter's light would leak under a box standing on it, so that light is refined below.
  const auto emits = [&](const LinkEnd& end) {
    return end.element ? scene_.material_of(scene_.patches[end.element->patch]).is_emitter() : node_emits_[end.node] != 0;
  };
  const auto crossed = [&](const LinkEnd& end) {
    return end.element ? visibility_ && is_crossed(*end.element) : node_crossed_[end.node] != 0;
  };
  const bool direct_into_crossed = (emits(x) && crossed(y)) || (emits(y) && crossed(x));
  if (gap > 0 && !direct_into_crossed && std::max(sx.area, sy.area) / (M_PI * gap * gap) <= settings_.eps) {
    cluster_links_.push_back({x, y, 1.0f});
    return;
  }
  // Open the larger end: a cluster into its two children, an element into its four, but an element
  // only once the ends are apart (near ones refine below as element pairs, as without clusters).
  const auto openable = [&](const LinkEnd& end) {
    return end.node >= 0 || (gap > 0 && end.element->area > min_area_ && end.element->depth < kMaxDepth);
  };
  const bool open_x = openable(x) && (!openable(y) || sx.radius >= sy.radius);
  const LinkEnd& opened = open_x ? x : y;
  const LinkEnd& other = open_x ? y : x;
  if (opened.node >= 0) {
    const ClusterNode& n = tree.node(opened.node);
    for (int child : n.children) descend(end_of_node(child), other, pairs, max_pairs);
    return;
  }
  Element& e = *opened.element;
  if (e.split()) count_split();
  for (auto& child : e.children) descend({-1, child.get()}, other, pairs, max_pairs);
}

// The share of stratified rays between points of the two ends that arrive, a cluster's points drawn
// over its patches by area; only rays between points that face each other count.
float Refiner::cluster_visible_fraction(const ClusterLink& link) {
  if (!visibility_) return 1.0f;
  const ClusterTree& tree = *clusters_;
  const int n = settings_.samples;
  // Elements' keys carry --seed; a cluster node's index is salted with it here.
  const auto seed_of = [&](const LinkEnd& end) {
    return end.element ? end.element->key : static_cast<std::uint64_t>(end.node) ^ (settings_.seed * 0x9E3779B97F4A7C15ull);
  };
  SampleRng rng(mix_seed(seed_of(link.a), seed_of(link.b) ^ (link.a.element ? 0xE1u : 0xC1u)));
  const auto pick_a = stratified_unit_square(n, rng);
  const auto pick_b = stratified_unit_square(n, rng);
  const auto point_of = [&](const LinkEnd& end, std::pair<double, double> pick, Vec3& normal) {
    if (end.element) {
      normal = scene_.patches[end.element->patch].normal;
      return end.element->point(pick.first, pick.second);
    }
    const Patch& p = scene_.patches[tree.patch_at(end.node, pick.first)];
    normal = p.normal;
    return polygon_point(p.corners, p.corner_count, pick.second, rng.uniform());
  };
  int seen = 0, facing = 0;
  for (int start = 0; start < n; start += 16) {
    const int count = std::min(16, n - start);
    Vec3 from[16], to[16], from_normals[16], to_normals[16];
    bool visible[16];
    for (int i = 0; i < count; ++i) {
      from[i] = point_of(link.a, pick_a[start + i], from_normals[i]);
      to[i] = point_of(link.b, pick_b[start + i], to_normals[i]);
    }
    visibility_->visible(from, from_normals, to, to_normals, count, visible);
    for (int i = 0; i < count; ++i) {
      const Vec3 d = to[i] - from[i];
      if (glm::dot(d, from_normals[i]) <= 0 || glm::dot(d, to_normals[i]) >= 0) continue;
      ++facing;
      seen += visible[i];
    }
  }
  rays_ += static_cast<std::uint64_t>(n);
  return facing > 0 ? static_cast<float>(seen) / static_cast<float>(facing) : 0.0f;
}

bool Refiner::refine_again(std::vector<Link>& links, const std::vector<double>& element_brightness) {
  element_brightness_ = &element_brightness;
  std::vector<std::vector<Link>> per_link(links.size());
  std::atomic<bool> split{false};
  link_count_ = 0;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, links.size(), 64), [&](const auto& range) {
    enable_flush_to_zero();
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      if (progress_ && progress_->cancelled()) throw Interrupted();
      refine(*links[i].receiver, *links[i].source, per_link[i], true, nullptr);
      if (per_link[i].size() != 1 || per_link[i][0].receiver != links[i].receiver ||
          per_link[i][0].source != links[i].source)
        split = true;
    }
  });
  std::vector<Link> refined;
  for (auto& batch : per_link) refined.insert(refined.end(), batch.begin(), batch.end());
  links.swap(refined);
  element_brightness_ = nullptr;
  return split.load();
}

}  // namespace penumbra

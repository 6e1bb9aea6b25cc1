#include "study/exact_reference.h"

#include "solver/math/geometry.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <utility>

#include "solver/errors.h"
#include "solver/refinement/form_factor.h"

namespace penumbra {

namespace {

// Depths (0 at x, 1 on the source's plane) below this are "at x": projecting from x there is unbounded.
constexpr double kApexDepth = 1e-9;
// Depths within this of 1 lie on the source's plane, which no segment from x to the source crosses.
constexpr double kSourcePlaneDepth = 1e-12;
// Intersections smaller than this fraction of the source are slivers of shared edges, not overlaps.
constexpr double kSliverAreaFraction = 1e-14;
// Visible or hidden form factors below this fraction of the unoccluded one are rounding residue.
constexpr double kRoundingFraction = 1e-12;
constexpr std::size_t kMaxInclusionExclusionTerms = std::size_t{1} << 20;

Vec3 unit_normal_of(const std::vector<Vec3>& polygon) {
  const Vec3 doubled = doubled_vector_area(polygon);
  const double length = glm::length(doubled);
  return length > 0 ? doubled / length : Vec3(0.0);
}

Vec3 mean_of(const std::vector<Vec3>& polygon) {
  Vec3 sum(0.0);
  for (const Vec3& p : polygon) sum += p;
  return sum / static_cast<double>(polygon.size());
}

// The source's plane as seen from x: depth grows from 0 at x to 1 on the plane.
struct SourcePlane {
  Vec3 point{0.0};
  Vec3 toward_x{0.0};  // unit normal on x's side
  double height = 0;   // distance from x to the plane
  double depth_of(const Vec3& x, const Vec3& p) const { return glm::dot(x - p, toward_x) / height; }
};

// The part of the source an occluder hides from x, on the source's plane; empty when it hides nothing.
std::vector<Vec3> shadow_on_source(const Vec3& x, const std::vector<Vec3>& lit_source,
                                   const SourcePlane& plane, const std::vector<Vec3>& occluder) {
  double min_depth = 1e300, max_depth = -1e300;
  for (const Vec3& p : occluder) {
    const double depth = plane.depth_of(x, p);
    min_depth = std::min(min_depth, depth);
    max_depth = std::max(max_depth, depth);
  }
  if (max_depth <= kApexDepth || min_depth >= 1 - kSourcePlaneDepth) return {};

  // Only the part between x and the source plane, inside the cone from x over the source, can block.
  std::vector<Vec3> blocking = clip_polygon_to_half_space(occluder, x, -plane.toward_x);
  blocking = clip_polygon_to_half_space(blocking, plane.point, plane.toward_x);
  const Vec3 inside = mean_of(lit_source);
  for (std::size_t i = 0; i < lit_source.size() && blocking.size() >= 3; ++i) {
    Vec3 side_normal = glm::cross(lit_source[i] - x, lit_source[(i + 1) % lit_source.size()] - x);
    if (glm::dot(side_normal, side_normal) == 0) continue;
    if (glm::dot(inside - x, side_normal) < 0) side_normal = -side_normal;
    blocking = clip_polygon_to_half_space(blocking, x, side_normal);
  }
  if (blocking.size() < 3) return {};

  double blocking_min_depth = 1e300, blocking_max_depth = -1e300;
  for (const Vec3& p : blocking) {
    const double depth = plane.depth_of(x, p);
    blocking_min_depth = std::min(blocking_min_depth, depth);
    blocking_max_depth = std::max(blocking_max_depth, depth);
  }
  // Inside the cone, depth near 0 means near x: a piece lying at x's level blocks nothing, a piece
  // rising from x toward the source blocks a cone of directions the projection cannot represent.
  if (blocking_max_depth <= kApexDepth) return {};
  if (blocking_min_depth < kApexDepth) {
    throw Error("exact direct light: an occluder passes through the receiver point (" +
                std::to_string(x.x) + ", " + std::to_string(x.y) + ", " + std::to_string(x.z) + ")");
  }

  std::vector<Vec3> projected;
  projected.reserve(blocking.size());
  for (const Vec3& p : blocking) projected.push_back(x + (p - x) / plane.depth_of(x, p));
  // Clipping the source by the shadow (not the reverse) returns the source's own vertices where the
  // shadow covers it, so an umbra comes out exactly 0.
  return intersect_convex_polygons(lit_source, projected, plane.toward_x);
}

struct FormFactorPair {
  double unoccluded = 0;
  double visible = 0;
};

// Form factor of the union of the shadows, by inclusion-exclusion; a depth-first walk that stops at
// empty intersections, since every superset of an empty intersection is empty too.
double union_form_factor(const Vec3& x, const Vec3& n, const std::vector<std::vector<Vec3>>& shadows,
                         const Vec3& plane_normal, double sliver_area) {
  double total = 0;
  std::size_t terms = 0;
  struct Frame {
    std::vector<Vec3> intersection;
    std::size_t next;
    double sign;
  };
  std::vector<Frame> stack;
  for (std::size_t k = 0; k < shadows.size(); ++k) stack.push_back({shadows[k], k + 1, 1.0});
  while (!stack.empty()) {
    Frame frame = std::move(stack.back());
    stack.pop_back();
    if (++terms > kMaxInclusionExclusionTerms) {
      throw Error("exact direct light: the occluders' shadows overlap in more than 2^20 ways");
    }
    total += frame.sign * point_to_polygon_form_factor(x, n, frame.intersection);
    for (std::size_t k = frame.next; k < shadows.size(); ++k) {
      std::vector<Vec3> deeper = intersect_convex_polygons(frame.intersection, shadows[k], plane_normal);
      if (deeper.size() >= 3 && polygon_area(deeper) > sliver_area) {
        stack.push_back({std::move(deeper), k + 1, -frame.sign});
      }
    }
  }
  return total;
}

FormFactorPair visible_and_unoccluded(const Vec3& x, const Vec3& n, const std::vector<Vec3>& source,
                                      const std::vector<const std::vector<Vec3>*>& occluders) {
  FormFactorPair result;
  const Vec3 source_normal = unit_normal_of(source);
  if (source.size() < 3 || glm::dot(source_normal, source_normal) == 0) return result;
  SourcePlane plane;
  plane.point = source[0];
  plane.toward_x = source_normal;
  plane.height = glm::dot(x - plane.point, source_normal);
  if (plane.height < 0) {
    plane.toward_x = -source_normal;
    plane.height = -plane.height;
  }
  if (plane.height == 0) return result;

  // The part of the source behind x's tangent plane sends nothing; dropping it narrows the cone.
  const std::vector<Vec3> lit_source = clip_polygon_to_half_space(source, x, n);
  if (lit_source.size() < 3) return result;
  result.unoccluded = point_to_polygon_form_factor(x, n, lit_source);
  if (result.unoccluded == 0) return result;

  const double sliver_area = kSliverAreaFraction * polygon_area(lit_source);
  std::vector<std::vector<Vec3>> shadows;
  for (const std::vector<Vec3>* occluder : occluders) {
    std::vector<Vec3> shadow = shadow_on_source(x, lit_source, plane, *occluder);
    if (shadow.size() >= 3 && polygon_area(shadow) > sliver_area) shadows.push_back(std::move(shadow));
  }
  const double hidden = union_form_factor(x, n, shadows, plane.toward_x, sliver_area);
  result.visible = std::clamp(result.unoccluded - hidden, 0.0, result.unoccluded);
  if (result.visible <= kRoundingFraction * result.unoccluded) result.visible = 0;
  if (hidden <= kRoundingFraction * result.unoccluded) result.visible = result.unoccluded;
  return result;
}

}  // namespace

std::optional<ExactDirectSetup> exact_direct_setup(const Scene& scene, int receiver_object,
                                                   std::string* reason) {
  auto reject = [reason](const std::string& why) -> std::optional<ExactDirectSetup> {
    if (reason) *reason = why;
    return std::nullopt;
  };
  const std::string receiver_name =
      receiver_object >= 0 && receiver_object < static_cast<int>(scene.objects.size())
          ? "'" + scene.objects[receiver_object].name + "'"
          : std::to_string(receiver_object);

  Vec3 lo(1e300), hi(-1e300);
  for (const Patch& patch : scene.patches) {
    for (int c = 0; c < patch.corner_count; ++c) {
      lo = glm::min(lo, patch.corners[c]);
      hi = glm::max(hi, patch.corners[c]);
    }
  }
  const double scene_size = scene.patches.empty() ? 0.0 : glm::length(hi - lo);

  ExactDirectSetup setup;
  setup.receiver_object = receiver_object;
  setup.exact_radiosity = true;
  Vec3 receiver_point(0.0);
  for (std::size_t p = 0; p < scene.patches.size(); ++p) {
    const Patch& patch = scene.patches[p];
    if (patch.object == receiver_object) {
      if (setup.receiver_patches.empty()) {
        setup.receiver_normal = patch.normal;
        receiver_point = patch.corners[0];
      }
      if (glm::dot(patch.normal, setup.receiver_normal) < 1 - 1e-9) {
        return reject("receiver " + receiver_name + ": patch from line " + std::to_string(patch.line) +
                      " does not face the same way as the others");
      }
      for (int c = 0; c < patch.corner_count; ++c) {
        if (std::abs(glm::dot(patch.corners[c] - receiver_point, setup.receiver_normal)) >
            1e-9 * scene_size) {
          return reject("receiver " + receiver_name + ": patch from line " +
                        std::to_string(patch.line) + " is not in the plane of the others");
        }
      }
      setup.receiver_patches.push_back(static_cast<int>(p));
      continue;
    }
    const Material& material = scene.material_of(patch);
    if (material.reflectance != Rgb(0.0)) setup.exact_radiosity = false;
    std::vector<Vec3> polygon(patch.corners.begin(), patch.corners.begin() + patch.corner_count);
    int emitter_index = -1;
    if (material.is_emitter()) {
      emitter_index = static_cast<int>(setup.emitters.size());
      setup.emitters.push_back({polygon, patch.normal, material.emission, static_cast<int>(p)});
    }
    setup.occluders.push_back(std::move(polygon));
    setup.occluder_emitter.push_back(emitter_index);
  }
  if (setup.receiver_patches.empty()) return reject("receiver " + receiver_name + " has no patches");
  if (setup.emitters.empty()) return reject("no patch outside receiver " + receiver_name + " emits");
  return setup;
}

double visible_form_factor(const Vec3& x, const Vec3& n, const std::vector<Vec3>& source,
                           const std::vector<std::vector<Vec3>>& occluders) {
  std::vector<const std::vector<Vec3>*> pointers;
  pointers.reserve(occluders.size());
  for (const std::vector<Vec3>& occluder : occluders) pointers.push_back(&occluder);
  return visible_and_unoccluded(x, n, source, pointers).visible;
}

double ExactDirectLight::most_penumbral_visibility() const {
  double best = 1.0;
  for (double v : visibility) {
    if (v * (1 - v) > best * (1 - best)) best = v;
  }
  return best;
}

ExactDirectLight exact_direct_light(const ExactDirectSetup& setup, const Vec3& x, const Vec3& n) {
  ExactDirectLight light;
  light.visibility.assign(setup.emitters.size(), 1.0);
  for (std::size_t e = 0; e < setup.emitters.size(); ++e) {
    const ExactEmitter& emitter = setup.emitters[e];
    // Emitters are one-sided: x behind the emitter's plane gets nothing from it.
    if (glm::dot(x - emitter.polygon[0], emitter.normal) <= 0) continue;
    std::vector<const std::vector<Vec3>*> occluders;
    occluders.reserve(setup.occluders.size());
    for (std::size_t o = 0; o < setup.occluders.size(); ++o) {
      if (setup.occluder_emitter[o] != static_cast<int>(e)) occluders.push_back(&setup.occluders[o]);
    }
    const FormFactorPair form_factor = visible_and_unoccluded(x, n, emitter.polygon, occluders);
    light.irradiance += emitter.emission * form_factor.visible;
    if (form_factor.unoccluded > 0) light.visibility[e] = form_factor.visible / form_factor.unoccluded;
  }
  return light;
}

Rgb exact_direct_radiosity(const ExactDirectSetup& setup, const Vec3& x, const Vec3& n, const Rgb& kd,
                           const Rgb& emission) {
  return emission + kd * exact_direct_light(setup, x, n).irradiance;
}

}  // namespace penumbra

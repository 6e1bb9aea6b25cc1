#include "solver/plan/effect_plan.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>
#include <vector>

namespace penumbra {
namespace {

bool is_grey(const Rgb& c) { return c.r == c.g && c.g == c.b; }


// Nothing can occlude when every patch has the whole scene on or in front of its plane: the scene
// is the inside of a convex hull (M1, M2, a closed box), and a segment between two surface points
// stays inside it. The answer is exactly that of testing every patch against every corner, found
// without testing them all (O(n^2) took a 1M-triangle bake's first minutes).
bool inside_convex_hull(const Scene& scene) {
  const double tolerance = 1e-9 * scene.size();
  const auto behind = [&](const Patch& p, const Vec3& c) { return glm::dot(c - p.corners[0], p.normal) < -tolerance; };
  std::vector<Vec3> corners;
  for (const Patch& q : scene.patches) corners.insert(corners.end(), q.corners.begin(), q.corners.begin() + q.corner_count);
  const auto lexicographic = [](const Vec3& a, const Vec3& b) { return std::tie(a.x, a.y, a.z) < std::tie(b.x, b.y, b.z); };
  std::sort(corners.begin(), corners.end(), lexicographic);
  corners.erase(std::unique(corners.begin(), corners.end()), corners.end());
  if (corners.empty()) return true;
  // A furnished scene has some patch with one of the scene's extreme corners behind it (a table top's
  // underside, below the ceiling's corners): the corners lowest along the 26 directions of a cube's
  // faces, edges and corners settle it at once.
  std::vector<Vec3> extremes;
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz) {
        const Vec3 d(dx, dy, dz);
        if (d == Vec3(0.0)) continue;
        extremes.push_back(*std::min_element(corners.begin(), corners.end(), [&](const Vec3& a, const Vec3& b) {
          return glm::dot(a, d) < glm::dot(b, d);
        }));
      }
  for (const Patch& p : scene.patches)
    for (const Vec3& e : extremes)
      if (behind(p, e)) return false;
  // Patches whose normals agree to 2^-40 (a tessellated wall) share the corner lowest along their
  // group's first normal. About the scene's centre, rounding stays below 1e-15 of its size, so the
  // lowest height bounds every corner's test to within 1e-12 of the size plus the normals' difference:
  // only a patch whose bound falls within that of the tolerance is tested against every corner.
  const Vec3 centre = 0.5 * (scene.bounds_min + scene.bounds_max);
  const double size = scene.size();
  using Key = std::tuple<long long, long long, long long>;
  const auto key = [](const Vec3& n) {
    return Key{std::llround(std::ldexp(n.x, 40)), std::llround(std::ldexp(n.y, 40)), std::llround(std::ldexp(n.z, 40))};
  };
  struct Lowest {
    Vec3 normal;
    Vec3 corner;
    double height;  // of corner along normal, about the centre
  };
  std::map<Key, Lowest> lowest;
  for (const Patch& p : scene.patches) {
    auto [group, added] = lowest.try_emplace(key(p.normal));
    Lowest& l = group->second;
    if (added) {
      l.normal = p.normal;
      l.height = HUGE_VAL;
      for (const Vec3& c : corners) {
        const double height = glm::dot(c - centre, l.normal);
        if (height < l.height) l.height = height, l.corner = c;
      }
    }
    const double margin = size * (glm::length(p.normal - l.normal) + 1e-12);
    if (l.height - glm::dot(p.corners[0] - centre, l.normal) - margin >= -tolerance) continue;
    if (behind(p, l.corner)) return false;  // the likeliest corner behind it, before all the others
    for (const Vec3& c : corners)
      if (behind(p, c)) return false;
  }
  return true;
}

// Closed: every directed edge a->b of a patch is matched by exactly one b->a of another patch, and
// none is used twice (positions compared after rounding relative to the scene's size).
bool closes_on_itself(const Scene& scene) {
  using Key = std::tuple<long long, long long, long long>;
  const double unit = 1e-7 * scene.size();
  const auto key = [&](const Vec3& p) {
    return Key{std::llround(p.x / unit), std::llround(p.y / unit), std::llround(p.z / unit)};
  };
  std::map<std::pair<Key, Key>, int> directed;
  for (const Patch& p : scene.patches)
    for (int i = 0; i < p.corner_count; ++i)
      ++directed[{key(p.corners[i]), key(p.corners[(i + 1) % p.corner_count])}];
  for (const auto& [edge, count] : directed) {
    const auto reverse = directed.find({edge.second, edge.first});
    if (count != 1 || reverse == directed.end() || reverse->second != 1) return false;
  }
  return !directed.empty();
}

}  // namespace

bool EffectPlan::light_passes_on(const Scene& scene, int receiver, int source) {
  const Material& r = scene.material_of(scene.patches[receiver]);
  const Material& s = scene.material_of(scene.patches[source]);
  return max_channel(r.reflectance) > 0 && (s.is_emitter() || max_channel(s.reflectance) > 0);
}

EffectPlan plan_effects(const Scene& scene, bool oracle_is_weighted) {
  EffectPlan plan;
  plan.trace_visibility = !inside_convex_hull(scene);
  plan.notes.push_back(plan.trace_visibility
                           ? "visibility: traced (some surface can occlude another)"
                           : "visibility: not traced (every surface faces into one convex hull, nothing can occlude)");
  plan.weight_penumbrae = oracle_is_weighted && plan.trace_visibility;
  if (oracle_is_weighted)
    plan.notes.push_back(plan.weight_penumbrae ? "penumbra weight: on"
                                               : "penumbra weight: off (no occlusion, so no penumbra can fall)");
  const bool grey = std::all_of(scene.materials.begin(), scene.materials.end(), [](const Material& m) {
    return is_grey(m.reflectance) && is_grey(m.emission);
  });
  plan.channels = grey ? 1 : 3;
  plan.closed_environment = closes_on_itself(scene);
  plan.notes.push_back(plan.closed_environment
                           ? "environment: closed (each receiver's form factors rescaled to sum to 1)"
                           : "environment: open (each receiver's form factors kept as sampled, capped only where it would reflect over 95% of its light)");
  plan.notes.push_back(grey ? "channels: 1 (every reflectance and emission is grey)" : "channels: 3 (RGB)");
  return plan;
}

}  // namespace penumbra

#include "solver/plan/effect_plan.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

namespace penumbra {
namespace {

bool is_grey(const Rgb& c) { return c.r == c.g && c.g == c.b; }


// Nothing can occlude when every patch has the whole scene on or in front of its plane: the scene
// is the inside of a convex hull (M1, M2, a closed box), and a segment between two surface points
// stays inside it.
bool inside_convex_hull(const Scene& scene) {
  const double tolerance = 1e-9 * scene.size();
  for (const Patch& p : scene.patches)
    for (const Patch& q : scene.patches)
      for (int i = 0; i < q.corner_count; ++i)
        if (glm::dot(q.corners[i] - p.corners[0], p.normal) < -tolerance) return false;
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

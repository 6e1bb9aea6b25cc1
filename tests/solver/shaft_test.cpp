// Shaft culling against brute force: a shaft is called empty only where no segment between the two
// lifted polygons meets the occluder, a search only where no patch meets the shaft, and culled bakes
// agree with bakes that trace every ray.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>

#include "solver/hierarchy/cluster_tree.h"
#include "solver/pipeline.h"
#include "solver/refinement/shaft.h"
#include "tests/solver/test_scenes.h"

namespace penumbra {
namespace {

using testing::load_example;
using testing::settings_for;

struct Polygon {
  std::array<Vec3, 4> corners{};
  int count = 3;
  Vec3 normal{0.0};
};

Polygon polygon(std::initializer_list<Vec3> corners) {
  Polygon p;
  p.count = 0;
  for (const Vec3& c : corners) p.corners[p.count++] = c;
  p.normal = glm::normalize(glm::cross(p.corners[1] - p.corners[0], p.corners[2] - p.corners[0]));
  return p;
}

// A random triangle or parallelogram about `centre`, of about `size`.
Polygon random_polygon(std::mt19937& rng, const Vec3& centre, double size) {
  std::uniform_real_distribution<double> unit(-1, 1);
  const Vec3 u(unit(rng), unit(rng), unit(rng)), v(unit(rng), unit(rng), unit(rng));
  if (rng() % 2) return polygon({centre - size * u, centre + size * u, centre + size * v});
  return polygon({centre - size * (u + v), centre + size * (u - v), centre + size * (u + v), centre + size * (v - u)});
}

// A uniform point of the triangle or parallelogram, by its own barycentric draw.
Vec3 random_point(std::mt19937& rng, const Polygon& p) {
  std::uniform_real_distribution<double> unit(0, 1);
  double a = unit(rng), b = unit(rng);
  if (p.count == 4) return p.corners[0] + a * (p.corners[1] - p.corners[0]) + b * (p.corners[3] - p.corners[0]);
  if (a + b > 1) a = 1 - a, b = 1 - b;
  return p.corners[0] + a * (p.corners[1] - p.corners[0]) + b * (p.corners[2] - p.corners[0]);
}

// Whether segment x-y meets triangle abc (Moller-Trumbore, closed).
bool segment_hits_triangle(const Vec3& x, const Vec3& y, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 d = y - x, e1 = b - a, e2 = c - a;
  const Vec3 h = glm::cross(d, e2);
  const double det = glm::dot(e1, h);
  if (std::abs(det) < 1e-300) return false;
  const Vec3 s = x - a;
  const double u = glm::dot(s, h) / det;
  const Vec3 q = glm::cross(s, e1);
  const double v = glm::dot(d, q) / det;
  const double t = glm::dot(e2, q) / det;
  return u >= 0 && v >= 0 && u + v <= 1 && t >= 0 && t <= 1;
}

Shaft shaft_of(const Polygon& a, const Polygon& b, double lift, double tolerance = 1e-12) {
  return Shaft(a.corners, a.count, a.normal, b.corners, b.count, b.normal, lift, tolerance);
}

// Distance from point p to segment a-b.
double distance_to_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const double t = std::clamp(glm::dot(p - a, b - a) / glm::dot(b - a, b - a), 0.0, 1.0);
  return glm::length(p - (a + t * (b - a)));
}

TEST(Shaft, EmptyOnlyWhereNoSegmentMeetsTheOccluder) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(-1, 1), along(0, 1), spread(0, 6);
  const double lift = 0.01;
  int blocked = 0, far = 0, far_called_empty = 0;
  for (int config = 0; config < 1000; ++config) {
    const Vec3 ca(unit(rng), unit(rng), unit(rng)), cb = ca + 4.0 * Vec3(unit(rng), unit(rng), unit(rng));
    const Polygon a = random_polygon(rng, ca, 0.5 + along(rng)), b = random_polygon(rng, cb, 0.5 + along(rng));
    const Shaft shaft = shaft_of(a, b, lift);
    // An occluder about a point along the centres' segment, moved off it by up to six units.
    const Vec3 on_segment = ca + along(rng) * (cb - ca);
    const Polygon q = random_polygon(rng, on_segment + spread(rng) * glm::normalize(Vec3(unit(rng), unit(rng), unit(rng))),
                                     0.05 + 0.3 * along(rng));
    bool hit = false;
    for (int k = 0; !hit && k < 4000; ++k) {
      const Vec3 x = random_point(rng, a) + lift * a.normal, y = random_point(rng, b) + lift * b.normal;
      for (int t = 1; !hit && t + 1 < q.count; ++t) hit = segment_hits_triangle(x, y, q.corners[0], q.corners[t], q.corners[t + 1]);
    }
    const bool may_meet = shaft.may_meet(q.corners, q.count, q.normal);
    if (hit) {
      ++blocked;
      EXPECT_TRUE(may_meet) << "config " << config;
    }
    // Both polygons lie within their bounding radius (plus the lift) of the centres' segment, so an
    // occluder whose every point lies farther than that from the segment is outside the hull.
    double reach = 0, q_radius = 0;
    for (int i = 0; i < a.count; ++i) reach = std::max(reach, glm::length(a.corners[i] - ca));
    for (int i = 0; i < b.count; ++i) reach = std::max(reach, glm::length(b.corners[i] - cb));
    Vec3 q_centre(0.0);
    for (int i = 0; i < q.count; ++i) q_centre += q.corners[i] / double(q.count);
    for (int i = 0; i < q.count; ++i) q_radius = std::max(q_radius, glm::length(q.corners[i] - q_centre));
    if (distance_to_segment(q_centre, ca, cb) > reach + lift + q_radius) {
      ++far;
      far_called_empty += !may_meet;
    }
  }
  // Enough of each kind for the assertions to mean something.
  EXPECT_GT(blocked, 100);
  EXPECT_GT(far, 100);
  EXPECT_GE(far_called_empty, 0.9 * far) << far_called_empty << " of " << far;
}

// A parallelogram about `centre` spanned by 2u and 2v.
Polygon parallelogram(const Vec3& centre, const Vec3& u, const Vec3& v) {
  return polygon({centre - u - v, centre + u - v, centre + u + v, centre - u + v});
}

// The search calls a shaft empty only where no patch may meet it, searched from the root and from the
// parent pair's answer alike; a patch it says it found does.
TEST(Shaft, SearchIsEmptyOnlyWhereNoPatchMeets) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> unit(-1, 1), at(-10, 10), size(0.2, 0.6);
  Scene scene;
  scene.materials.resize(1);
  for (int i = 0; i < 400; ++i) {
    const Polygon t = random_polygon(rng, Vec3(at(rng), at(rng), at(rng)), size(rng));
    Patch p;
    p.corners = t.corners;
    p.corner_count = t.count;
    p.normal = t.normal;
    scene.patches.push_back(p);
  }
  const ClusterTree tree(scene);
  const auto none_meets = [&](const Shaft& shaft) {
    for (const Patch& p : scene.patches)
      if (shaft.may_meet(p)) return false;
    return true;
  };
  const double lift = 0.01;
  int empty = 0, held = 0, quarters_empty = 0;
  for (int pair = 0; pair < 400; ++pair) {
    const Vec3 ca(at(rng), at(rng), at(rng)), cb = ca + 3.0 * glm::normalize(Vec3(unit(rng), unit(rng), unit(rng)));
    const Polygon a = parallelogram(ca, Vec3(unit(rng), unit(rng), unit(rng)), Vec3(unit(rng), unit(rng), unit(rng)));
    const Polygon b = random_polygon(rng, cb, 1);
    const Shaft shaft = shaft_of(a, b, lift);
    const ShaftSearch search = search_shaft(shaft, tree, scene, nullptr);
    if (search.nodes.empty()) {
      ++empty;
      EXPECT_TRUE(none_meets(shaft)) << "pair " << pair;
      continue;
    }
    ++held;
    if (search.found >= 0) {
      EXPECT_TRUE(shaft.may_meet(scene.patches[search.found])) << "pair " << pair;
    }
    // The quarters of a, searched from what the whole pair's search left.
    const std::array<Vec3, 4>& c = a.corners;
    for (int q = 0; q < 4; ++q) {
      const Polygon quarter = polygon({c[q], 0.5 * (c[q] + c[(q + 1) % 4]), 0.25 * (c[0] + c[1] + c[2] + c[3]),
                                       0.5 * (c[q] + c[(q + 3) % 4])});
      const Shaft part = shaft_of(quarter, b, lift);
      if (search_shaft(part, tree, scene, &search).nodes.empty()) {
        ++quarters_empty;
        EXPECT_TRUE(none_meets(part)) << "pair " << pair << " quarter " << q;
      }
    }
  }
  EXPECT_GT(empty, 40);
  EXPECT_GT(held, 40);
  EXPECT_GT(quarters_empty, 10);
}

// The unit cube's floor, walls and a box standing on the floor, as the oracle's rays see them.
TEST(Shaft, PatchesThatTouchAreCulledUnlessTheyCanBlock) {
  const double lift = 1e-5;
  const Polygon floor = polygon({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}});           // faces +z
  const Polygon back = polygon({{0, 1, 0}, {1, 1, 0}, {1, 1, 1}, {0, 1, 1}});            // faces -y
  const Polygon left = polygon({{0, 0, 0}, {0, 1, 0}, {0, 1, 1}, {0, 0, 1}});            // faces +x
  const Polygon ceiling = polygon({{0, 0, 1}, {0, 1, 1}, {1, 1, 1}, {1, 0, 1}});         // faces -z
  // The floor's corner beside the left and back walls, and the back wall's lower left corner.
  const Polygon floor_corner = polygon({{0, 0.5, 0}, {0.5, 0.5, 0}, {0.5, 1, 0}, {0, 1, 0}});
  const Polygon back_corner = polygon({{0, 1, 0}, {0.5, 1, 0}, {0.5, 1, 0.5}, {0, 1, 0.5}});
  const Shaft corner = shaft_of(floor_corner, back_corner, lift);
  // The left wall touches both along their edges; the ceiling is far off.
  EXPECT_FALSE(corner.may_meet(left.corners, left.count, left.normal));
  EXPECT_FALSE(corner.may_meet(ceiling.corners, ceiling.count, ceiling.normal));
  EXPECT_FALSE(corner.may_meet(floor.corners, floor.count, floor.normal));  // the floor's own patch
  EXPECT_FALSE(corner.may_meet(back.corners, back.count, back.normal));     // the back wall's own patch
  // A box side standing on the floor between them blocks; one beside the shaft, touching it, does not.
  const Polygon between = polygon({{0.2, 0.8, 0}, {0.3, 0.8, 0}, {0.3, 0.8, 0.1}, {0.2, 0.8, 0.1}});
  EXPECT_TRUE(corner.may_meet(between.corners, between.count, between.normal));
  const Polygon beside = polygon({{0.5, 0.6, 0}, {0.5, 0.9, 0}, {0.5, 0.9, 0.2}, {0.5, 0.6, 0.2}});
  EXPECT_FALSE(corner.may_meet(beside.corners, beside.count, beside.normal));
  // A leg through the floor: rays from the floor to its part below cross the floor's own patch.
  const Polygon leg = polygon({{0.5, 0.2, 0.3}, {0.5, 0.3, 0.3}, {0.5, 0.3, -0.3}, {0.5, 0.2, -0.3}});  // faces -x
  const Polygon floor_beside_leg = polygon({{0.1, 0.1, 0}, {0.4, 0.1, 0}, {0.4, 0.4, 0}, {0.1, 0.4, 0}});
  EXPECT_TRUE(shaft_of(floor_beside_leg, leg, lift).may_meet(floor.corners, floor.count, floor.normal));
}

struct Bake {
  SolverSettings settings;
  EffectPlan plan;
  Solution solution;
};

Bake bake(const Scene& scene, double eps, ShaftCulling culling) {
  Bake b;
  b.settings = settings_for("tebw", eps);
  b.settings.shaft_culling = culling;
  b.solution = solve_scene(scene, b.settings, nullptr, &b.plan);
  return b;
}

// 5480 as "5,480", as the effects line writes counts.
std::string with_commas(std::size_t n) {
  std::string digits = std::to_string(n);
  for (int i = static_cast<int>(digits.size()) - 3; i > 0; i -= 3) digits.insert(static_cast<std::size_t>(i), ",");
  return digits;
}

// Per patch, the area-weighted mean over its leaves and the mean over its gathered vertices.
std::pair<std::vector<double>, std::vector<double>> patch_means(const Scene& scene, const Solution& s) {
  std::vector<double> leaf_mean(scene.patches.size(), 0), area(scene.patches.size(), 0);
  for (const Leaf& l : s.leaves) leaf_mean[l.patch] += l.area * max_channel(l.radiosity), area[l.patch] += l.area;
  for (std::size_t p = 0; p < leaf_mean.size(); ++p) leaf_mean[p] /= area[p];
  std::vector<double> vertex_mean(scene.patches.size(), 0), vertices(scene.patches.size(), 0);
  for (std::size_t v = 0; v < s.mesh.positions.size(); ++v)
    vertex_mean[s.mesh.vertex_patch[v]] += max_channel(s.mesh.radiosity[v]), ++vertices[s.mesh.vertex_patch[v]];
  for (std::size_t p = 0; p < vertex_mean.size(); ++p) vertex_mean[p] /= vertices[p];
  return {leaf_mean, vertex_mean};
}

// A culled bake traces no ray that the brute force finds blocked, so it makes the same links from the
// same samples, and each patch's mean radiosity, over leaves and over gathered vertices, agrees: measured
// the same bits on both scenes; 1e-4 leaves room for a sample whose single-precision ray grazes a wall
// it only touches (one of a link's 16 samples moves one of ~1e5 links).
TEST(Shaft, CulledBakesAgreeWithBruteForceWithFewerRays) {
  for (const auto& [name, eps] : {std::pair<const char*, double>{"cornell", 0.1}, {"m4", 0.05}}) {
    const Scene scene = load_example(name);
    const Bake on = bake(scene, eps, ShaftCulling::on), off = bake(scene, eps, ShaftCulling::off);
    const SolveStats &culled = on.solution.stats, &brute = off.solution.stats;
    EXPECT_LT(culled.rays, brute.rays) << name;
    EXPECT_LT(on.solution.gather_rays(), off.solution.gather_rays()) << name;
    EXPECT_NEAR(static_cast<double>(culled.links), static_cast<double>(brute.links), 1e-3 * brute.links) << name;
    const auto [on_leaves, on_vertices] = patch_means(scene, on.solution);
    const auto [off_leaves, off_vertices] = patch_means(scene, off.solution);
    for (std::size_t p = 0; p < scene.patches.size(); ++p) {
      EXPECT_NEAR(on_leaves[p], off_leaves[p], 1e-4 * off_leaves[p]) << name << " patch " << p;
      EXPECT_NEAR(on_vertices[p], off_vertices[p], 1e-4 * off_vertices[p]) << name << " patch " << p;
    }
    // Every link is counted once; only culling finds empty shafts, and occluders in the light's.
    for (const SolveStats* s : {&culled, &brute}) {
      EXPECT_EQ(s->links_traced + s->links_unoccluded, s->links) << name;
      EXPECT_EQ(s->weight_emitters_traced, 1u) << name;  // one light
      EXPECT_GT(s->weight_elements_traced, 0u) << name;
    }
    EXPECT_GT(culled.links_unoccluded, 0u) << name;
    EXPECT_GT(culled.weight_occluders, 0u) << name;
    EXPECT_EQ(brute.links_unoccluded, 0u) << name;
    EXPECT_EQ(brute.weight_occluders, 0u) << name;
    // Cluster links (M4 at this Feps has some) are never culled, and the line says so.
    EXPECT_EQ(culled.cluster_links, brute.cluster_links) << name;
    const std::string cluster_clause =
        culled.cluster_links == 0 ? "" : ", and all " + with_commas(culled.cluster_links) + " cluster links";
    const std::string culled_note = effects_per_link_note(culled, on.plan, on.settings);
    EXPECT_EQ(culled_note.rfind("visibility: " + with_commas(culled.links_traced) + " of " + with_commas(culled.links) +
                                    " links need rays (the rest have empty shafts)" + cluster_clause + "; weighting: 1 emitter, ", 0),
              0u) << culled_note;
    const std::string brute_note = effects_per_link_note(brute, off.plan, off.settings);
    EXPECT_EQ(brute_note.rfind("visibility: all " + with_commas(brute.links) + " links need rays (--shaft-culling off)" +
                                   cluster_clause + "; weighting: 1 emitter (rays from ", 0),
              0u) << brute_note;
  }
}

// Where nothing can occlude, every link is seen whole and no ray is cast.
TEST(Shaft, NoRaysWhereNothingCanOcclude) {
  const Bake m1 = bake(load_example("m1"), 0.01, ShaftCulling::on);
  EXPECT_GT(m1.solution.stats.links, 0u);
  EXPECT_EQ(m1.solution.stats.links_unoccluded, m1.solution.stats.links);
  EXPECT_EQ(m1.solution.stats.rays, 0u);
  EXPECT_EQ(effects_per_link_note(m1.solution.stats, m1.plan, m1.settings),
            "visibility: none of " + with_commas(m1.solution.stats.links) + " links needs rays (nothing can occlude)");
}

}  // namespace
}  // namespace penumbra

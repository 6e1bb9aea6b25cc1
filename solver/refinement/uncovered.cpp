#include "solver/refinement/uncovered.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <vector>

namespace penumbra {
namespace {

constexpr int kPointsPerSide = 3;
constexpr int kRaysPerPoint = 4;

// A tangent frame about the unit normal n.
void tangents(const Vec3& n, Vec3& t1, Vec3& t2) {
  t1 = glm::normalize(std::abs(n.x) > 0.5 ? glm::cross(n, Vec3(0, 1, 0)) : glm::cross(n, Vec3(1, 0, 0)));
  t2 = glm::cross(n, t1);
}

// The leaf's uncovered share; adds the rays cast to rays.
float leaf_uncovered_share(const Element& leaf, const Vec3& normal, const VisibilityOracle& visibility, std::uint64_t& rays) {
  SampleRng rng(mix_seed(leaf.key ^ 0x5EE5u, static_cast<std::uint64_t>(leaf.patch)));
  int uncovered = 0;
  for (int a = 0; a < kPointsPerSide; ++a)
    for (int b = 0; b < kPointsPerSide; ++b)
      uncovered += point_is_uncovered(leaf.point((a + 0.5) / kPointsPerSide, (b + 0.5) / kPointsPerSide), normal,
                                      visibility, kRaysPerPoint, rng, rays);
  return static_cast<float>(uncovered) / (kPointsPerSide * kPointsPerSide);
}

}  // namespace

bool point_is_uncovered(const Vec3& x, const Vec3& n, const VisibilityOracle& visibility, int rays, SampleRng& rng,
                        std::uint64_t& cast) {
  Vec3 t1, t2;
  tangents(n, t1, t2);
  for (const auto& [u, v] : stratified_unit_square(rays, rng)) {
    const double radius = std::sqrt(v), phi = 2 * M_PI * u;
    const Vec3 d = radius * std::cos(phi) * t1 + radius * std::sin(phi) * t2 + std::sqrt(std::max(0.0, 1 - v)) * n;
    ++cast;
    if (visibility.reaches_front_or_escapes(x, n, d)) return true;
  }
  return false;
}

std::uint64_t measure_uncovered(Hierarchy& hierarchy, const VisibilityOracle& visibility) {
  std::vector<Element*> leaves;
  for (int p = 0; p < hierarchy.patch_count(); ++p)
    for_each_element(hierarchy.root(p), [&](Element& e) {
      if (e.is_leaf()) leaves.push_back(&e);
    });
  const Scene& scene = hierarchy.scene();
  std::vector<std::uint64_t> rays(leaves.size(), 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leaves.size(), 64), [&](const auto& range) {
    enable_flush_to_zero();
    for (std::size_t i = range.begin(); i != range.end(); ++i)
      leaves[i]->uncovered = leaf_uncovered_share(*leaves[i], scene.patches[leaves[i]->patch].normal, visibility, rays[i]);
  });
  std::uint64_t total = 0;
  for (std::uint64_t r : rays) total += r;
  return total;
}

}  // namespace penumbra

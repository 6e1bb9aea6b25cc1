#include "solver/refinement/sampling.h"

#include <utility>

namespace penumbra {

namespace {

// A uniform integer in [0, bound): Lemire's multiply-shift, no division (this runs for every link).
std::uint32_t below(std::uint32_t bound, SampleRng& rng) {
  return static_cast<std::uint32_t>(((rng.next() >> 32) * bound) >> 32);
}

}  // namespace

std::vector<std::pair<double, double>> stratified_unit_square(int n, SampleRng& rng) {
  // Both coordinates permuted: the i-th points of two calls, paired as kernel samples, must not
  // share a row (that correlation biased occluded form factors by 3% on the Cornell floor). The
  // permutations are built in place, row in .first and column in .second (small integers are exact).
  std::vector<std::pair<double, double>> points(n);
  for (int i = 0; i < n; ++i) points[i] = {i, i};
  for (int i = n - 1; i > 0; --i) std::swap(points[i].first, points[below(i + 1, rng)].first);
  for (int i = n - 1; i > 0; --i) std::swap(points[i].second, points[below(i + 1, rng)].second);
  for (auto& [u, v] : points) {
    u = (u + rng.uniform()) / n;
    v = (v + rng.uniform()) / n;
  }
  return points;
}

}  // namespace penumbra

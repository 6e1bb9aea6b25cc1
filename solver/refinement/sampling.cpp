#include "solver/refinement/sampling.h"

#include <numeric>

namespace penumbra {

namespace {

std::vector<int> random_permutation(int n, SampleRng& rng) {
  std::vector<int> p(n);
  std::iota(p.begin(), p.end(), 0);
  for (int i = n - 1; i > 0; --i) std::swap(p[i], p[rng.next() % (i + 1)]);
  return p;
}

}  // namespace

std::vector<std::pair<double, double>> stratified_unit_square(int n, SampleRng& rng) {
  // Both coordinates permuted: the i-th points of two calls, paired as kernel samples, must not
  // share a row (that correlation biased occluded form factors by 3% on the Cornell floor).
  const std::vector<int> row = random_permutation(n, rng), column = random_permutation(n, rng);
  std::vector<std::pair<double, double>> points(n);
  for (int i = 0; i < n; ++i) points[i] = {(row[i] + rng.uniform()) / n, (column[i] + rng.uniform()) / n};
  return points;
}

}  // namespace penumbra

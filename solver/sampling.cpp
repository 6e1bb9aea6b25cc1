#include "solver/sampling.h"

#include <numeric>

namespace penumbra {

std::vector<std::pair<double, double>> stratified_unit_square(int n, SampleRng& rng) {
  std::vector<int> column(n);
  std::iota(column.begin(), column.end(), 0);
  for (int i = n - 1; i > 0; --i) std::swap(column[i], column[rng.next() % (i + 1)]);
  std::vector<std::pair<double, double>> points(n);
  for (int i = 0; i < n; ++i)
    points[i] = {(i + rng.uniform()) / n, (column[i] + rng.uniform()) / n};
  return points;
}

}  // namespace penumbra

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
  // permutations are of small integers, on the stack for the usual counts (this runs for every link).
  constexpr int kOnStack = 128;
  std::uint32_t stack_rows[kOnStack], stack_columns[kOnStack];
  std::vector<std::uint32_t> heap(n > kOnStack ? 2 * static_cast<std::size_t>(n) : 0);
  std::uint32_t* rows = n > kOnStack ? heap.data() : stack_rows;
  std::uint32_t* columns = n > kOnStack ? heap.data() + n : stack_columns;
  for (int i = 0; i < n; ++i) rows[i] = columns[i] = static_cast<std::uint32_t>(i);
  for (int i = n - 1; i > 0; --i) std::swap(rows[i], rows[below(i + 1, rng)]);
  for (int i = n - 1; i > 0; --i) std::swap(columns[i], columns[below(i + 1, rng)]);
  std::vector<std::pair<double, double>> points(n);
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform();
    const double v = rng.uniform();
    points[i] = {(rows[i] + u) / n, (columns[i] + v) / n};
  }
  return points;
}

}  // namespace penumbra

#include "study/error_metrics.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "solver/errors.h"

namespace penumbra {

GridErrors grid_errors(const std::vector<Rgb>& reference, const std::vector<Rgb>& test,
                       const std::vector<bool>& valid, const std::vector<bool>& penumbra) {
  const std::size_t cells = reference.size();
  if (test.size() != cells || (!valid.empty() && valid.size() != cells) ||
      (!penumbra.empty() && penumbra.size() != cells)) {
    throw Error("grid errors: the reference has " + std::to_string(cells) + " cells, the test " +
                std::to_string(test.size()) + ", the valid mask " + std::to_string(valid.size()) +
                " and the penumbra mask " + std::to_string(penumbra.size()));
  }
  GridErrors errors;
  double sum_squares = 0, sum_squares_penumbra = 0;
  for (std::size_t i = 0; i < cells; ++i) {
    if (!valid.empty() && !valid[i]) continue;
    const Rgb difference = glm::abs(test[i] - reference[i]);
    const double error = std::max({difference.x, difference.y, difference.z});
    errors.reference_max = std::max({errors.reference_max, reference[i].x, reference[i].y, reference[i].z});
    errors.max_abs = std::max(errors.max_abs, error);
    sum_squares += error * error;
    ++errors.valid_cells;
    if (!penumbra.empty() && penumbra[i]) {
      sum_squares_penumbra += error * error;
      ++errors.penumbra_cells;
    }
  }
  if (errors.valid_cells == 0) throw Error("grid errors: no valid cell");
  if (!(errors.reference_max > 0)) throw Error("grid errors: the reference is zero on every valid cell");
  errors.rms = std::sqrt(sum_squares / static_cast<double>(errors.valid_cells)) / errors.reference_max;
  if (errors.penumbra_cells > 0) {
    errors.rms_penumbra =
        std::sqrt(sum_squares_penumbra / static_cast<double>(errors.penumbra_cells)) / errors.reference_max;
  }
  errors.max_abs /= errors.reference_max;
  return errors;
}

std::vector<bool> penumbra_mask(const std::vector<double>& visibility, double tolerance) {
  std::vector<bool> mask(visibility.size());
  for (std::size_t i = 0; i < visibility.size(); ++i) {
    mask[i] = visibility[i] > tolerance && visibility[i] < 1 - tolerance;
  }
  return mask;
}

}  // namespace penumbra

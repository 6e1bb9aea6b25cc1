// Error of a radiosity grid against a reference grid (the seed's measure: RMS error of the penumbra on
// a 64x64 mesh over the receiver), normalised by the reference's maximum so that scenes of any
// brightness compare.
#pragma once

#include <cstddef>
#include <vector>

#include "solver/scene/scene.h"

namespace penumbra {

struct GridErrors {
  double rms = 0;              // over valid cells, divided by reference_max
  double rms_penumbra = 0;     // over valid penumbra cells, divided by reference_max; 0 if there are none
  double max_abs = 0;          // over valid cells, divided by reference_max
  double reference_max = 0;    // largest channel of the reference over valid cells
  std::size_t valid_cells = 0;
  std::size_t penumbra_cells = 0;
};

// A cell's error is the largest of its three channels' absolute errors (no luminance weighting, so a
// wrong colour in one channel counts in full). valid and penumbra are per cell; an empty valid means
// every cell is valid, an empty penumbra means no cell is. Throws Error when the sizes differ or the
// reference is zero (or there is no valid cell), where the normalisation is undefined.
GridErrors grid_errors(const std::vector<Rgb>& reference, const std::vector<Rgb>& test,
                       const std::vector<bool>& valid = {}, const std::vector<bool>& penumbra = {});

// Marks the cells whose visibility of the light (fraction of the source seen) is strictly between 0
// and 1: the penumbra. tolerance widens "0" and "1" for visibilities carrying rounding error.
std::vector<bool> penumbra_mask(const std::vector<double>& visibility, double tolerance = 0.0);

}  // namespace penumbra

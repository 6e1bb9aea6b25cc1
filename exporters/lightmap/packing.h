// Packing of a generated atlas: chart rectangles, with their gutters, on shelves of one image.
#pragma once

#include <vector>

#include "exporters/lightmap/charts.h"

namespace penumbra::lightmaps {

// Empty texels on every side of each generated chart at least, so that bilinear lookups and
// dilation never reach a neighbouring chart.
constexpr int kMinGutter = 2;

struct Packing {
  std::vector<glm::ivec2> origin;  // lower-left texel of each chart's rectangle (gutter included)
  int width = 0, height = 0;
};

// The texels a chart takes at `density` texels per scene unit, its gutter on every side included.
glm::ivec2 chart_rectangle(const Chart& chart, double density, int gutter);

// Shelf packing: rectangles by decreasing height, left to right, a new shelf when a row is full.
Packing pack_charts(const std::vector<Chart>& charts, double density, int gutter, int shelf_width);

// The largest texel density whose packing fits `side` texels on its longest side, or 0 if none does.
double fitting_density(const std::vector<Chart>& charts, int gutter, int side);

}  // namespace penumbra::lightmaps

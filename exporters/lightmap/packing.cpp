// Packing: chart rectangles placed on shelves, and the largest texel density that fits a side.
#include "exporters/lightmap/packing.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numeric>

namespace penumbra::lightmaps {
namespace {

bool fits(const Packing& packing, int side) { return packing.width <= side && packing.height <= side; }

}  // namespace

glm::ivec2 chart_rectangle(const Chart& chart, double density, int gutter) {
  const Vec2 texels = chart.extent() * density;
  return {std::max(1, static_cast<int>(std::ceil(texels.x - 1e-9))) + 2 * gutter,
          std::max(1, static_cast<int>(std::ceil(texels.y - 1e-9))) + 2 * gutter};
}

Packing pack_charts(const std::vector<Chart>& charts, double density, int gutter, int shelf_width) {
  std::vector<glm::ivec2> sizes;
  for (const Chart& chart : charts) sizes.push_back(chart_rectangle(chart, density, gutter));
  std::vector<std::size_t> order(charts.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return sizes[a].y > sizes[b].y || (sizes[a].y == sizes[b].y && sizes[a].x > sizes[b].x);
  });
  Packing packing;
  packing.origin.resize(charts.size());
  int x = 0, shelf_y = 0, shelf_height = 0;
  for (std::size_t i : order) {
    if (x > 0 && x + sizes[i].x > shelf_width) {
      shelf_y += shelf_height;
      x = 0;
      shelf_height = 0;
    }
    packing.origin[i] = {x, shelf_y};
    x += sizes[i].x;
    shelf_height = std::max(shelf_height, sizes[i].y);
    packing.width = std::max(packing.width, x);
  }
  packing.height = shelf_y + shelf_height;
  return packing;
}

double fitting_density(const std::vector<Chart>& charts, int gutter, int side) {
  double largest_extent = 0;
  for (const Chart& chart : charts) largest_extent = std::max({largest_extent, chart.extent().x, chart.extent().y});
  double high = (side - 2 * gutter) / largest_extent;
  if (fits(pack_charts(charts, high, gutter, side), side)) return high;
  double low = high * 1e-6;
  if (!fits(pack_charts(charts, low, gutter, side), side)) return 0;
  for (int step = 0; step < 48; ++step) {
    const double middle = std::sqrt(low * high);
    (fits(pack_charts(charts, middle, gutter, side), side) ? low : high) = middle;
  }
  return low;
}

}  // namespace penumbra::lightmaps

#include "solver/refinement/box_overlaps.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace penumbra {
namespace {

// Cells per axis at most, and cells one box may cover before it is tested against every box instead.
constexpr double kMaxCellsPerAxis = 1 << 20;
constexpr std::int64_t kMaxCellsPerBox = 4096;

}  // namespace

std::vector<std::pair<int, int>> overlapping_boxes(const std::vector<Box>& boxes) {
  const int n = static_cast<int>(boxes.size());
  std::vector<std::pair<int, int>> pairs;
  if (n < 2) return pairs;
  Vec3 lo = boxes[0].lo, hi = boxes[0].hi;
  std::vector<double> sides(n);
  for (int i = 0; i < n; ++i) {
    lo = glm::min(lo, boxes[i].lo);
    hi = glm::max(hi, boxes[i].hi);
    const Vec3 side = boxes[i].hi - boxes[i].lo;
    sides[i] = std::max({side.x, side.y, side.z});
  }
  // Cells the size of the median box, so that a typical box covers a few of them.
  std::nth_element(sides.begin(), sides.begin() + n / 2, sides.end());
  const Vec3 extent = hi - lo;
  const double scene_side = std::max({extent.x, extent.y, extent.z});
  const double cell = std::max({sides[n / 2], scene_side / kMaxCellsPerAxis, 1e-300});
  const auto cell_of = [&](double x, double origin) { return static_cast<std::int64_t>(std::floor((x - origin) / cell)); };
  const auto key_of = [&](const Vec3& point) {
    return (static_cast<std::uint64_t>(cell_of(point.x, lo.x)) << 42) |
           (static_cast<std::uint64_t>(cell_of(point.y, lo.y)) << 21) | static_cast<std::uint64_t>(cell_of(point.z, lo.z));
  };

  // (cell key, box) for every cell a box covers; boxes covering too many cells are tested against all.
  std::vector<std::pair<std::uint64_t, int>> entries;
  std::vector<int> large;
  for (int i = 0; i < n; ++i) {
    const Box& b = boxes[i];
    const std::int64_t x0 = cell_of(b.lo.x, lo.x), x1 = cell_of(b.hi.x, lo.x);
    const std::int64_t y0 = cell_of(b.lo.y, lo.y), y1 = cell_of(b.hi.y, lo.y);
    const std::int64_t z0 = cell_of(b.lo.z, lo.z), z1 = cell_of(b.hi.z, lo.z);
    if ((x1 - x0 + 1) * (y1 - y0 + 1) * (z1 - z0 + 1) > kMaxCellsPerBox) {
      large.push_back(i);
      continue;
    }
    for (std::int64_t x = x0; x <= x1; ++x)
      for (std::int64_t y = y0; y <= y1; ++y)
        for (std::int64_t z = z0; z <= z1; ++z)
          entries.emplace_back((static_cast<std::uint64_t>(x) << 42) | (static_cast<std::uint64_t>(y) << 21) |
                                   static_cast<std::uint64_t>(z),
                               i);
  }
  std::sort(entries.begin(), entries.end());
  for (std::size_t begin = 0; begin < entries.size();) {
    std::size_t end = begin + 1;
    while (end < entries.size() && entries[end].first == entries[begin].first) ++end;
    // A pair is listed once, in the cell of its overlap's lowest corner (which both boxes cover).
    for (std::size_t a = begin; a < end; ++a)
      for (std::size_t b = a + 1; b < end; ++b) {
        const Box& first = boxes[entries[a].second];
        const Box& second = boxes[entries[b].second];
        if (boxes_overlap(first, second) && key_of(glm::max(first.lo, second.lo)) == entries[begin].first)
          pairs.emplace_back(entries[a].second, entries[b].second);  // entries sort by box within a cell
      }
    begin = end;
  }
  // Two large boxes meet in both of their loops: the one listed first takes the pair.
  std::vector<char> is_large(n, 0);
  for (int p : large) is_large[p] = 1;
  for (int p : large)
    for (int q = 0; q < n; ++q)
      if (q != p && !(is_large[q] && q < p) && boxes_overlap(boxes[p], boxes[q])) pairs.emplace_back(std::min(p, q), std::max(p, q));
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

}  // namespace penumbra

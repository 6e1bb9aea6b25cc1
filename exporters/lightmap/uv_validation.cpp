// UV validation: an object's OBJ UVs are kept only when every face has them, in range, not
// degenerate and not overlapping another face's (a grid over their bounds keeps that near linear).
#include "exporters/lightmap/uv_validation.h"

#include <algorithm>
#include <cmath>

#include "exporters/lightmap/uv_geometry.h"

namespace penumbra::lightmaps {
namespace {

// OBJ UVs this far outside [0,1] are still taken as in range (exporters round).
constexpr double kUvRangeTolerance = 1e-6;

// The cell of a coordinate along a row of `count` cells, clamped before converting so that far or
// non-finite points stay defined.
int cell_index(double value, double low, double size, int count) {
  const double cell = (value - low) / size;
  return cell >= 0 ? static_cast<int>(std::min(cell, count - 1.0)) : 0;
}

// True when any two triangles overlap. A uniform grid over their bounds keeps it near linear; each
// pair is tested only in the lowest cell both bounding boxes share.
bool any_overlap(const std::vector<Triangle2>& triangles, double tolerance) {
  if (triangles.size() < 2) return false;
  Box2 all;
  std::vector<Box2> boxes;
  boxes.reserve(triangles.size());
  for (const Triangle2& t : triangles) {
    boxes.push_back(bounds_of(t));
    all.add(boxes.back().min);
    all.add(boxes.back().max);
  }
  const int side = std::clamp(static_cast<int>(std::sqrt(static_cast<double>(triangles.size()))), 1, 512);
  const Vec2 extent = glm::max(all.max - all.min, Vec2(1e-300));
  auto cell_of = [&](double value, double low, double size) { return cell_index(value, low, size / side, side); };
  struct CellRange {
    int x0, y0, x1, y1;
  };
  std::vector<CellRange> ranges(triangles.size());
  std::vector<std::vector<int>> cells(static_cast<std::size_t>(side) * side);
  for (std::size_t i = 0; i < triangles.size(); ++i) {
    CellRange& r = ranges[i];
    r = {cell_of(boxes[i].min.x, all.min.x, extent.x), cell_of(boxes[i].min.y, all.min.y, extent.y),
         cell_of(boxes[i].max.x, all.min.x, extent.x), cell_of(boxes[i].max.y, all.min.y, extent.y)};
    for (int y = r.y0; y <= r.y1; ++y) {
      for (int x = r.x0; x <= r.x1; ++x) cells[static_cast<std::size_t>(y) * side + x].push_back(static_cast<int>(i));
    }
  }
  for (int y = 0; y < side; ++y) {
    for (int x = 0; x < side; ++x) {
      const std::vector<int>& cell = cells[static_cast<std::size_t>(y) * side + x];
      for (std::size_t a = 0; a < cell.size(); ++a) {
        for (std::size_t b = a + 1; b < cell.size(); ++b) {
          const CellRange& ra = ranges[cell[a]];
          const CellRange& rb = ranges[cell[b]];
          if (std::max(ra.x0, rb.x0) != x || std::max(ra.y0, rb.y0) != y) continue;
          if (triangles_overlap(triangles[cell[a]], triangles[cell[b]], tolerance)) return true;
        }
      }
    }
  }
  return false;
}

}  // namespace

std::string uv_problem(const Scene& scene, const std::vector<int>& patches, bool* absent) {
  int with_uv = 0;
  for (int p : patches) with_uv += scene.patches[p].has_uv ? 1 : 0;
  *absent = with_uv == 0;
  if (with_uv == 0) return "no UVs";
  if (with_uv < static_cast<int>(patches.size())) return "UVs on only some faces";
  std::vector<Triangle2> triangles;
  for (int p : patches) {
    const Patch& patch = scene.patches[p];
    for (int c = 0; c < patch.corner_count; ++c) {
      const Vec2& uv = patch.uv[c];
      if (!std::isfinite(uv.x) || !std::isfinite(uv.y) || uv.x < -kUvRangeTolerance ||
          uv.y < -kUvRangeTolerance || uv.x > 1 + kUvRangeTolerance || uv.y > 1 + kUvRangeTolerance) {
        return "out-of-range UVs";
      }
    }
    for (int half = 0; half < triangle_count(patch); ++half) {
      const std::array<int, 3> c = triangle_corners(half);
      const Triangle2 t{patch.uv[c[0]], patch.uv[c[1]], patch.uv[c[2]]};
      if (!(std::abs(signed_area(t)) > 1e-14)) return "degenerate UVs";
      triangles.push_back(t);
    }
  }
  if (any_overlap(triangles, kOverlapTolerance)) return "overlapping UVs";
  return "";
}

}  // namespace penumbra::lightmaps

// Charting: faces joined across shared edges into near-coplanar charts that never fold over
// themselves, each oriented to its smallest bounding rectangle.
#include "exporters/lightmap/charts.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <tuple>
#include <unordered_map>
#include <utility>

#include "exporters/lightmap/uv_geometry.h"

namespace penumbra::lightmaps {
namespace {

// Faces join a chart when their normal is within 10 degrees of the chart's first normal.
constexpr double kChartNormalCosine = 0.98480775301220806;  // cos(10 degrees)

// An orthonormal in-plane basis, right-handed with the normal so that counter-clockwise faces stay
// counter-clockwise in the chart: walls get u horizontal and v up, floors u along x.
std::pair<Vec3, Vec3> plane_basis(const Vec3& normal) {
  const Vec3 reference = std::abs(normal.y) < 0.999 ? Vec3(0, 1, 0) : Vec3(0, 0, 1);
  const Vec3 tangent = glm::normalize(std::abs(normal.y) < 0.999 ? glm::cross(reference, normal)
                                                                   : glm::cross(normal, reference));
  return {tangent, glm::cross(normal, tangent)};
}

// Convex hull (Andrew's monotone chain), counter-clockwise.
std::vector<Vec2> convex_hull(std::vector<Vec2> points) {
  std::sort(points.begin(), points.end(),
            [](const Vec2& a, const Vec2& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  if (points.size() < 3) return points;
  std::vector<Vec2> hull(2 * points.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    while (k >= 2 && cross2(hull[k - 1] - hull[k - 2], points[i] - hull[k - 2]) <= 0) --k;
    hull[k++] = points[i];
  }
  for (std::size_t i = points.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && cross2(hull[k - 1] - hull[k - 2], points[i] - hull[k - 2]) <= 0) --k;
    hull[k++] = points[i];
  }
  hull.resize(k - 1);
  return hull;
}

// Turns the chart's basis in its plane to the smallest bounding rectangle (one side lies along a
// hull edge), landscape, so that tilted faces do not waste texels and shelves pack tightly.
void orient_chart(const Scene& scene, Chart& chart) {
  std::vector<Vec2> points;
  for (int p : chart.patches) {
    const Patch& patch = scene.patches[p];
    for (int c = 0; c < patch.corner_count; ++c) points.push_back(chart.project(patch.corners[c]));
  }
  const std::vector<Vec2> hull = convex_hull(points);
  Vec2 best_axis(1, 0);
  double best_area = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Vec2 edge = hull[(i + 1) % hull.size()] - hull[i];
    const double length = glm::length(edge);
    if (!(length > 0)) continue;
    const Vec2 axis = edge / length, normal(-axis.y, axis.x);
    Box2 box;
    for (const Vec2& q : hull) box.add({glm::dot(q, axis), glm::dot(q, normal)});
    const Vec2 size = box.max - box.min;
    if (size.x * size.y < best_area * (1 - 1e-9)) {
      best_area = size.x * size.y;
      best_axis = size.x >= size.y ? axis : Vec2(-axis.y, axis.x);
    }
  }
  const Vec3 tangent = best_axis.x * chart.tangent + best_axis.y * chart.bitangent;
  const Vec3 bitangent = -best_axis.y * chart.tangent + best_axis.x * chart.bitangent;
  chart.tangent = glm::normalize(tangent);
  chart.bitangent = glm::normalize(bitangent);
  // Bounds from the corners themselves, so that they and the later mapping use one formula.
  Box2 box;
  for (int p : chart.patches) {
    const Patch& patch = scene.patches[p];
    for (int c = 0; c < patch.corner_count; ++c) box.add(chart.project(patch.corners[c]));
  }
  chart.min = box.min;
  chart.max = box.max;
}

// A key per corner for finding shared edges: its position quantised to the scene's weld tolerance,
// so that corners sharing an input vertex id meet, and so do corners of faces without ids.
class CornerKeys {
 public:
  explicit CornerKeys(const Scene& scene) : quantum_(std::max(scene.size(), 1e-300) * 1e-9) {}

  std::int64_t key(const Patch& patch, int corner) {
    const Vec3 q = glm::round(patch.corners[corner] / quantum_);
    const auto position = std::make_tuple(static_cast<std::int64_t>(q.x), static_cast<std::int64_t>(q.y),
                                          static_cast<std::int64_t>(q.z));
    return keys_.emplace(position, static_cast<std::int64_t>(keys_.size())).first->second;
  }

 private:
  double quantum_;
  std::map<std::tuple<std::int64_t, std::int64_t, std::int64_t>, std::int64_t> keys_;
};

// Triangles of a chart in a hash grid, to refuse faces whose projection would fold over faces
// already in the chart (a gently winding surface can come back over itself).
class ChartCoverage {
 public:
  explicit ChartCoverage(double cell_size) : cell_size_(cell_size) {}

  bool overlaps(const Triangle2& t) const {
    bool found = false;
    visit_cells(t, [&](std::int64_t cell) {
      const auto it = cells_.find(cell);
      if (it == cells_.end()) return;
      for (int index : it->second) {
        if (triangles_overlap(t, triangles_[index], kOverlapTolerance * cell_size_)) found = true;
      }
    });
    return found;
  }

  void add(const Triangle2& t) {
    const int index = static_cast<int>(triangles_.size());
    triangles_.push_back(t);
    visit_cells(t, [&](std::int64_t cell) { cells_[cell].push_back(index); });
  }

 private:
  template <typename Visit>
  void visit_cells(const Triangle2& t, Visit&& visit) const {
    const Box2 box = bounds_of(t);
    const auto x0 = static_cast<std::int64_t>(std::floor(box.min.x / cell_size_));
    const auto y0 = static_cast<std::int64_t>(std::floor(box.min.y / cell_size_));
    const auto x1 = static_cast<std::int64_t>(std::floor(box.max.x / cell_size_));
    const auto y1 = static_cast<std::int64_t>(std::floor(box.max.y / cell_size_));
    for (std::int64_t y = y0; y <= y1; ++y) {
      for (std::int64_t x = x0; x <= x1; ++x) {
        visit(static_cast<std::int64_t>((static_cast<std::uint64_t>(y) << 32) ^ static_cast<std::uint32_t>(x)));
      }
    }
  }

  double cell_size_;
  std::vector<Triangle2> triangles_;
  std::unordered_map<std::int64_t, std::vector<int>> cells_;
};

std::vector<Triangle2> projected_triangles(const Scene& scene, const Chart& chart, int p) {
  const Patch& patch = scene.patches[p];
  std::vector<Triangle2> triangles;
  for (int half = 0; half < triangle_count(patch); ++half) {
    const std::array<int, 3> c = triangle_corners(half);
    triangles.push_back({chart.project(patch.corners[c[0]]), chart.project(patch.corners[c[1]]),
                         chart.project(patch.corners[c[2]])});
  }
  return triangles;
}

}  // namespace

std::vector<Chart> build_charts(const Scene& scene, const std::vector<int>& patches) {
  CornerKeys keys(scene);
  std::map<std::pair<std::int64_t, std::int64_t>, std::vector<int>> edge_faces;
  double total_area = 0;
  for (std::size_t local = 0; local < patches.size(); ++local) {
    const Patch& patch = scene.patches[patches[local]];
    total_area += patch.area;
    for (int c = 0; c < patch.corner_count; ++c) {
      std::int64_t a = keys.key(patch, c), b = keys.key(patch, (c + 1) % patch.corner_count);
      if (a == b) continue;
      if (a > b) std::swap(a, b);
      edge_faces[{a, b}].push_back(static_cast<int>(local));
    }
  }
  const double cell_size = 2 * std::sqrt(total_area / static_cast<double>(patches.size()));

  std::vector<int> chart_of(patches.size(), -1);
  std::vector<Chart> charts;
  for (std::size_t seed = 0; seed < patches.size(); ++seed) {
    if (chart_of[seed] >= 0) continue;
    const int chart_index = static_cast<int>(charts.size());
    Chart chart;
    const Patch& first = scene.patches[patches[seed]];
    chart.origin = first.corners[0];
    std::tie(chart.tangent, chart.bitangent) = plane_basis(first.normal);
    ChartCoverage coverage(cell_size);
    std::vector<std::size_t> queue{seed};
    chart_of[seed] = chart_index;
    for (const Triangle2& t : projected_triangles(scene, chart, patches[seed])) coverage.add(t);
    for (std::size_t next = 0; next < queue.size(); ++next) {
      const std::size_t local = queue[next];
      chart.patches.push_back(patches[local]);
      const Patch& patch = scene.patches[patches[local]];
      for (int c = 0; c < patch.corner_count; ++c) {
        std::int64_t a = keys.key(patch, c), b = keys.key(patch, (c + 1) % patch.corner_count);
        if (a == b) continue;
        if (a > b) std::swap(a, b);
        for (int neighbour : edge_faces[{a, b}]) {
          if (chart_of[neighbour] >= 0) continue;
          const Patch& candidate = scene.patches[patches[neighbour]];
          if (glm::dot(candidate.normal, first.normal) < kChartNormalCosine) continue;
          const std::vector<Triangle2> triangles = projected_triangles(scene, chart, patches[neighbour]);
          if (std::any_of(triangles.begin(), triangles.end(),
                          [&](const Triangle2& t) { return coverage.overlaps(t); })) {
            continue;
          }
          for (const Triangle2& t : triangles) coverage.add(t);
          chart_of[neighbour] = chart_index;
          queue.push_back(static_cast<std::size_t>(neighbour));
        }
      }
    }
    orient_chart(scene, chart);
    charts.push_back(std::move(chart));
  }
  return charts;
}

}  // namespace penumbra::lightmaps

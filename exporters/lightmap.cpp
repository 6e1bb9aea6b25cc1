#include "exporters/lightmap.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <exception>
#include <fstream>
#include <limits>
#include <map>
#include <numeric>
#include <set>
#include <system_error>
#include <thread>
#include <tuple>
#include <unordered_map>
#include <utility>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>
#include <fmt/format.h>

#include "solver/errors.h"

namespace penumbra {
namespace {

namespace fs = std::filesystem;

// Faces join a chart when their normal is within 10 degrees of the chart's first normal.
constexpr double kChartNormalCosine = 0.98480775301220806;  // cos(10 degrees)
constexpr int kMinLightmapSide = 16;
constexpr int kMinGutter = 2;
constexpr int kMaxLightmapSide = 16384;
// OBJ UVs this far outside [0,1] are still taken as in range (exporters round).
constexpr double kUvRangeTolerance = 1e-6;
// Triangles overlap when their interiors share more than this (in UV, or relative chart units):
// faces that merely touch along an edge or at a corner do not.
constexpr double kOverlapTolerance = 1e-9;
// Texels are box-filtered over a regular grid of this many samples per side (exact at the texel
// centre for the piecewise-linear reconstruction).
constexpr int kSamplesPerSide = 3;

using Triangle2 = std::array<Vec2, 3>;

double cross2(const Vec2& a, const Vec2& b) { return a.x * b.y - a.y * b.x; }

double signed_area(const Triangle2& t) { return 0.5 * cross2(t[1] - t[0], t[2] - t[0]); }

// A patch is one triangle (0,1,2) or a quad split along its 0-2 diagonal: (0,1,2) and (0,2,3).
int triangle_count(const Patch& patch) { return patch.corner_count == 4 ? 2 : 1; }

std::array<int, 3> triangle_corners(int half) {
  return half == 0 ? std::array<int, 3>{0, 1, 2} : std::array<int, 3>{0, 2, 3};
}

// Separating-axis test over the edge normals of `a`: true when some axis separates the two
// triangles or lets them only touch.
bool separated_by_edges_of(const Triangle2& a, const Triangle2& b, double tolerance) {
  for (int i = 0; i < 3; ++i) {
    const Vec2 edge = a[(i + 1) % 3] - a[i];
    const double length = glm::length(edge);
    if (!(length > 0)) continue;
    const Vec2 axis(-edge.y / length, edge.x / length);
    double a_min = std::numeric_limits<double>::infinity(), a_max = -a_min;
    double b_min = a_min, b_max = -a_min;
    for (int k = 0; k < 3; ++k) {
      const double pa = glm::dot(axis, a[k]), pb = glm::dot(axis, b[k]);
      a_min = std::min(a_min, pa);
      a_max = std::max(a_max, pa);
      b_min = std::min(b_min, pb);
      b_max = std::max(b_max, pb);
    }
    if (a_max - b_min <= tolerance || b_max - a_min <= tolerance) return true;
  }
  return false;
}

bool triangles_overlap(const Triangle2& a, const Triangle2& b, double tolerance) {
  return !separated_by_edges_of(a, b, tolerance) && !separated_by_edges_of(b, a, tolerance);
}

// The cell of a coordinate along a row of `count` cells, clamped before converting so that far or
// non-finite points stay defined.
int cell_index(double value, double low, double size, int count) {
  const double cell = (value - low) / size;
  return cell >= 0 ? static_cast<int>(std::min(cell, count - 1.0)) : 0;
}

struct Box2 {
  Vec2 min{std::numeric_limits<double>::infinity()};
  Vec2 max{-std::numeric_limits<double>::infinity()};
  void add(const Vec2& p) {
    min = glm::min(min, p);
    max = glm::max(max, p);
  }
};

Box2 bounds_of(const Triangle2& t) {
  Box2 box;
  for (const Vec2& p : t) box.add(p);
  return box;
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

std::vector<int> object_patches(const Scene& scene, int object) {
  std::vector<int> patches;
  for (std::size_t p = 0; p < scene.patches.size(); ++p) {
    if (scene.patches[p].object == object) patches.push_back(static_cast<int>(p));
  }
  return patches;
}

// Why the OBJ's own UVs of an object cannot be used, or an empty string when they can; `absent`
// is set when no face has UVs at all (not worth a warning).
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

// An orthonormal in-plane basis, right-handed with the normal so that counter-clockwise faces stay
// counter-clockwise in the chart: walls get u horizontal and v up, floors u along x.
std::pair<Vec3, Vec3> plane_basis(const Vec3& normal) {
  const Vec3 reference = std::abs(normal.y) < 0.999 ? Vec3(0, 1, 0) : Vec3(0, 0, 1);
  const Vec3 tangent = glm::normalize(std::abs(normal.y) < 0.999 ? glm::cross(reference, normal)
                                                                   : glm::cross(normal, reference));
  return {tangent, glm::cross(normal, tangent)};
}

struct Chart {
  std::vector<int> patches;
  Vec3 origin{0.0}, tangent{0.0}, bitangent{0.0};
  Vec2 min{0.0}, max{0.0};  // bounds of the projected corners, in scene units
  Vec2 project(const Vec3& p) const { return {glm::dot(p - origin, tangent), glm::dot(p - origin, bitangent)}; }
  Vec2 extent() const { return max - min; }
};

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

// Charts: faces grown across shared edges while their normals stay within 10 degrees of the first
// face's and their projection onto its plane covers nothing already in the chart.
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

struct Packing {
  std::vector<glm::ivec2> origin;  // lower-left texel of each chart's rectangle (gutter included)
  int width = 0, height = 0;
};

glm::ivec2 chart_rectangle(const Chart& chart, double density, int gutter) {
  const Vec2 texels = chart.extent() * density;
  return {std::max(1, static_cast<int>(std::ceil(texels.x - 1e-9))) + 2 * gutter,
          std::max(1, static_cast<int>(std::ceil(texels.y - 1e-9))) + 2 * gutter};
}

// Shelf packing: rectangles by decreasing height, left to right, a new shelf when a row is full.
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

bool fits(const Packing& packing, int side) { return packing.width <= side && packing.height <= side; }

// The largest texel density whose packing fits `side` texels on its longest side, or 0 if none does.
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

std::string sanitised_file_stem(const std::string& name, int object) {
  std::string stem;
  for (char c : name) {
    const bool allowed = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                         c == '_' || c == '.' || c == '-';
    stem += allowed ? c : '_';
  }
  if (stem.empty() || stem.find_first_not_of('.') == std::string::npos) stem = fmt::format("object{}", object);
  return stem;
}

std::string lowercase(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

void check_options(const LightmapOptions& options) {
  if (!std::isfinite(options.texel_density) || options.texel_density < 0) {
    throw OptionError(fmt::format("lightmap texel density must be 0 or a positive number, got {}",
                                  options.texel_density));
  }
  if (options.resolution < kMinLightmapSide || options.resolution > kMaxLightmapSide) {
    throw OptionError(fmt::format("lightmap resolution must be in [{}, {}], got {}", kMinLightmapSide,
                                  kMaxLightmapSide, options.resolution));
  }
  if (options.gutter < kMinGutter || 2 * options.gutter >= options.resolution) {
    throw OptionError(fmt::format("lightmap gutter must be at least 2 texels and leave room in a {}-texel "
                                  "lightmap, got {}", options.resolution, options.gutter));
  }
}

// Generates the atlas of one object: fills the UVs and chart of its patches and its image size.
void generate_atlas(const Scene& scene, const std::vector<int>& patches, const LightmapOptions& options,
                    ObjectLightmap& lightmap, LightmapAtlas& atlas, std::vector<std::string>* warnings) {
  const std::vector<Chart> charts = build_charts(scene, patches);
  const std::string& name = scene.objects[lightmap.object].name;
  const int gutter = options.gutter;
  double density = options.texel_density;
  Packing packing;
  double largest_extent = 0;
  for (const Chart& chart : charts) largest_extent = std::max({largest_extent, chart.extent().x, chart.extent().y});
  if (density * largest_extent > kMaxLightmapSide) {
    throw OptionError(fmt::format("object '{}': texel density {} gives a chart of {:.0f} texels, beyond {} a side",
                                  name, density, density * largest_extent, kMaxLightmapSide));
  }
  if (density > 0) {
    int widest = 0;
    double rectangle_area = 0;
    for (const Chart& chart : charts) {
      const glm::ivec2 size = chart_rectangle(chart, density, gutter);
      widest = std::max(widest, size.x);
      rectangle_area += static_cast<double>(size.x) * size.y;
    }
    // Shelves about as wide as a square holding every rectangle.
    const int shelf_width = std::max(widest, static_cast<int>(std::ceil(std::sqrt(rectangle_area))));
    packing = pack_charts(charts, density, gutter, shelf_width);
  } else {
    int side = options.resolution;
    while ((density = fitting_density(charts, gutter, side)) == 0 && side < kMaxLightmapSide) {
      side = std::min(2 * side, kMaxLightmapSide);
    }
    if (density == 0) {
      throw OptionError(fmt::format("object '{}': its {} charts do not fit a {}-texel lightmap", name,
                                    charts.size(), kMaxLightmapSide));
    }
    packing = pack_charts(charts, density, gutter, side);
    if (side != options.resolution && warnings != nullptr) {
      warnings->push_back(fmt::format("object '{}': its {} charts do not fit a {}-texel lightmap; it is {}x{}",
                                      name, charts.size(), options.resolution, packing.width, packing.height));
    }
  }
  if (packing.width > kMaxLightmapSide || packing.height > kMaxLightmapSide) {
    throw OptionError(fmt::format("object '{}': texel density {} gives a {}x{} lightmap, beyond {} texels a side",
                                  name, density, packing.width, packing.height, kMaxLightmapSide));
  }
  lightmap.width = packing.width;
  lightmap.height = packing.height;
  lightmap.generated_uvs = true;
  lightmap.chart_count = static_cast<int>(charts.size());
  lightmap.texel_density = density;
  lightmap.gutter = gutter;
  const Vec2 image(packing.width, packing.height);
  for (std::size_t c = 0; c < charts.size(); ++c) {
    const Chart& chart = charts[c];
    const Vec2 offset = Vec2(packing.origin[c]) + Vec2(gutter);
    for (int p : chart.patches) {
      const Patch& patch = scene.patches[p];
      atlas.patch_chart[p] = static_cast<int>(c);
      for (int k = 0; k < patch.corner_count; ++k) {
        atlas.patch_uv[p][k] = (offset + (chart.project(patch.corners[k]) - chart.min) * density) / image;
      }
    }
  }
}

// ---- Rendering the lightmap of one object ----

// The reconstruction on the patches of one object, as radiosity_at gives it, with each patch's
// conforming triangles binned in a grid over its plane: radiosity_at tries a patch's triangles one
// by one, and a refined patch has thousands. Points in no triangle go to radiosity_at itself.
class PatchReconstruction {
 public:
  PatchReconstruction(const ConformingMesh& mesh, const Scene& scene, const std::vector<int>& patches)
      : mesh_(mesh) {
    for (int p : patches) {
      if (static_cast<std::size_t>(p) + 1 >= mesh.patch_triangle_begin.size()) continue;
      const std::size_t begin = mesh.patch_triangle_begin[p], end = mesh.patch_triangle_begin[p + 1];
      if (end - begin < kTrianglesWorthAGrid) continue;
      grids_.emplace(p, build_grid(scene.patches[p], begin, end));
    }
  }

  Rgb at(int patch, const Vec3& point) const {
    const auto found = grids_.find(patch);
    if (found == grids_.end()) return radiosity_at(mesh_, patch, point);
    const Grid& grid = found->second;
    const Vec2 q = grid.project(point);
    const int x = cell_index(q.x, grid.min.x, grid.cell.x, grid.side);
    const int y = cell_index(q.y, grid.min.y, grid.cell.y, grid.side);
    const std::size_t cell = static_cast<std::size_t>(y) * grid.side + x;
    for (std::size_t k = grid.begin[cell]; k < grid.begin[cell + 1]; ++k) {
      const std::array<int, 3>& triangle = mesh_.triangles[grid.triangles[k]];
      const Triangle2 flat{grid.project(mesh_.positions[triangle[0]]), grid.project(mesh_.positions[triangle[1]]),
                           grid.project(mesh_.positions[triangle[2]])};
      const double area = cross2(flat[1] - flat[0], flat[2] - flat[0]);
      const double w1 = cross2(q - flat[0], flat[2] - flat[0]) / area;
      const double w2 = cross2(flat[1] - flat[0], q - flat[0]) / area;
      const double w0 = 1 - w1 - w2;
      if (w0 >= -1e-12 && w1 >= -1e-12 && w2 >= -1e-12) {
        return w0 * mesh_.radiosity[triangle[0]] + w1 * mesh_.radiosity[triangle[1]] +
               w2 * mesh_.radiosity[triangle[2]];
      }
    }
    return radiosity_at(mesh_, patch, point);
  }

 private:
  static constexpr std::size_t kTrianglesWorthAGrid = 16;

  struct Grid {
    Vec3 origin{0.0}, tangent{0.0}, bitangent{0.0};
    Vec2 min{0.0}, cell{1.0};
    int side = 1;
    std::vector<std::size_t> begin;  // triangles of cell i: triangles[begin[i], begin[i+1])
    std::vector<int> triangles;
    Vec2 project(const Vec3& p) const { return {glm::dot(p - origin, tangent), glm::dot(p - origin, bitangent)}; }
  };

  Grid build_grid(const Patch& patch, std::size_t begin, std::size_t end) const {
    Grid grid;
    grid.origin = patch.corners[0];
    std::tie(grid.tangent, grid.bitangent) = plane_basis(patch.normal);
    std::vector<Box2> boxes;
    Box2 all;
    for (std::size_t t = begin; t < end; ++t) {
      Box2 box;
      for (int corner : mesh_.triangles[t]) box.add(grid.project(mesh_.positions[corner]));
      all.add(box.min);
      all.add(box.max);
      boxes.push_back(box);
    }
    grid.side = std::clamp(static_cast<int>(std::sqrt(static_cast<double>(end - begin))), 1, 256);
    grid.min = all.min;
    grid.cell = glm::max((all.max - all.min) / double(grid.side), Vec2(1e-300));
    auto cell_range = [&](const Box2& box) {
      return std::array<int, 4>{cell_index(box.min.x, grid.min.x, grid.cell.x, grid.side),
                                cell_index(box.min.y, grid.min.y, grid.cell.y, grid.side),
                                cell_index(box.max.x, grid.min.x, grid.cell.x, grid.side),
                                cell_index(box.max.y, grid.min.y, grid.cell.y, grid.side)};
    };
    const std::size_t cells = static_cast<std::size_t>(grid.side) * grid.side;
    grid.begin.assign(cells + 1, 0);
    for (const Box2& box : boxes) {
      const std::array<int, 4> r = cell_range(box);
      for (int y = r[1]; y <= r[3]; ++y) {
        for (int x = r[0]; x <= r[2]; ++x) ++grid.begin[static_cast<std::size_t>(y) * grid.side + x + 1];
      }
    }
    std::partial_sum(grid.begin.begin(), grid.begin.end(), grid.begin.begin());
    grid.triangles.resize(grid.begin.back());
    std::vector<std::size_t> cursor(grid.begin.begin(), grid.begin.end() - 1);
    for (std::size_t t = begin; t < end; ++t) {
      const std::array<int, 4> r = cell_range(boxes[t - begin]);
      for (int y = r[1]; y <= r[3]; ++y) {
        for (int x = r[0]; x <= r[2]; ++x) {
          grid.triangles[cursor[static_cast<std::size_t>(y) * grid.side + x]++] = static_cast<int>(t);
        }
      }
    }
    return grid;
  }

  const ConformingMesh& mesh_;
  std::unordered_map<int, Grid> grids_;
};


struct TexelTriangle {
  int patch;
  Triangle2 texel;                 // corners in texel units: x = u * width, y = v * height
  std::array<Vec3, 3> surface;     // the same corners on the patch
};

Vec3 barycentric(const Triangle2& t, const Vec2& p) {
  const double area = cross2(t[1] - t[0], t[2] - t[0]);
  const double b1 = cross2(p - t[0], t[2] - t[0]) / area;
  const double b2 = cross2(t[1] - t[0], p - t[0]) / area;
  return {1 - b1 - b2, b1, b2};
}

Vec2 closest_point_on_segment(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double length_squared = glm::dot(ab, ab);
  const double s = length_squared > 0 ? std::clamp(glm::dot(p - a, ab) / length_squared, 0.0, 1.0) : 0.0;
  return a + s * ab;
}

// Conservative rasterisation: the texel square [x,x+1]x[y,y+1] shares area with the triangle.
bool texel_touches(const Triangle2& t, int x, int y) {
  const Triangle2 lower{Vec2(x, y), Vec2(x + 1, y), Vec2(x + 1, y + 1)};
  const Triangle2 upper{Vec2(x, y), Vec2(x + 1, y + 1), Vec2(x, y + 1)};
  return triangles_overlap(t, lower, 1e-9) || triangles_overlap(t, upper, 1e-9);
}

struct LightmapImage {
  int width = 0, height = 0;
  std::vector<Rgb> texels;        // row y = 0 at the bottom (v = 0)
  std::vector<std::uint8_t> covered;
};

LightmapImage render_object(const Solution& solution, const LightmapAtlas& atlas, const ObjectLightmap& lightmap) {
  const Scene& scene = *solution.scene;
  const int width = lightmap.width, height = lightmap.height;
  const Vec2 image(width, height);
  std::vector<TexelTriangle> triangles;
  for (std::size_t p = 0; p < scene.patches.size(); ++p) {
    const Patch& patch = scene.patches[p];
    if (patch.object != lightmap.object) continue;
    for (int half = 0; half < triangle_count(patch); ++half) {
      const std::array<int, 3> c = triangle_corners(half);
      TexelTriangle t{static_cast<int>(p), {}, {}};
      for (int k = 0; k < 3; ++k) {
        t.texel[k] = atlas.patch_uv[p][c[k]] * image;
        t.surface[k] = patch.corners[c[k]];
      }
      if (std::abs(signed_area(t.texel)) > 0) triangles.push_back(t);
    }
  }

  // Which triangles touch each texel, as compressed rows: texel i has entries [begin[i], begin[i+1]).
  const std::size_t texel_count = static_cast<std::size_t>(width) * height;
  std::vector<std::size_t> begin(texel_count + 1, 0);
  std::vector<int> touching;
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<std::size_t> cursor;
    if (pass == 1) {
      std::partial_sum(begin.begin(), begin.end(), begin.begin());
      touching.resize(begin.back());
      cursor.assign(begin.begin(), begin.end() - 1);
    }
    for (std::size_t t = 0; t < triangles.size(); ++t) {
      const Box2 box = bounds_of(triangles[t].texel);
      const int x0 = std::clamp(static_cast<int>(std::floor(box.min.x)), 0, width - 1);
      const int y0 = std::clamp(static_cast<int>(std::floor(box.min.y)), 0, height - 1);
      const int x1 = std::clamp(static_cast<int>(std::ceil(box.max.x)) - 1, 0, width - 1);
      const int y1 = std::clamp(static_cast<int>(std::ceil(box.max.y)) - 1, 0, height - 1);
      for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) {
          if (!texel_touches(triangles[t].texel, x, y)) continue;
          const std::size_t i = static_cast<std::size_t>(y) * width + x;
          if (pass == 0) {
            ++begin[i + 1];
          } else {
            touching[cursor[i]++] = static_cast<int>(t);
          }
        }
      }
    }
  }

  const PatchReconstruction reconstruction(solution.mesh, scene, object_patches(scene, lightmap.object));

  // Each sample of the texel's square is read where it lies on a triangle, or at the nearest
  // point of the triangles that touch the texel when it lies outside them all.
  auto sample = [&](std::size_t texel, const Vec2& point) {
    const TexelTriangle* nearest = nullptr;
    Vec2 nearest_point{0.0};
    double nearest_distance = std::numeric_limits<double>::infinity();
    for (std::size_t k = begin[texel]; k < begin[texel + 1]; ++k) {
      const TexelTriangle& t = triangles[touching[k]];
      const Vec3 weights = barycentric(t.texel, point);
      if (weights.x >= -1e-12 && weights.y >= -1e-12 && weights.z >= -1e-12) {
        nearest = &t;
        nearest_point = point;
        break;
      }
      for (int e = 0; e < 3; ++e) {
        const Vec2 q = closest_point_on_segment(point, t.texel[e], t.texel[(e + 1) % 3]);
        const double distance = glm::length(q - point);
        if (distance < nearest_distance) {
          nearest_distance = distance;
          nearest = &t;
          nearest_point = q;
        }
      }
    }
    const Vec3 w = glm::clamp(barycentric(nearest->texel, nearest_point), 0.0, 1.0);
    const Vec3 surface_point = (w.x * nearest->surface[0] + w.y * nearest->surface[1] + w.z * nearest->surface[2]) /
                               (w.x + w.y + w.z);
    return reconstruction.at(nearest->patch, surface_point);
  };

  LightmapImage result;
  result.width = width;
  result.height = height;
  result.texels.assign(texel_count, Rgb(0.0));
  result.covered.assign(texel_count, 0);
  const unsigned thread_count = std::clamp(std::thread::hardware_concurrency(), 1u, 16u);
  std::vector<std::exception_ptr> failures(thread_count);
  auto render_rows = [&](unsigned first_row) {
    try {
      for (int y = static_cast<int>(first_row); y < height; y += static_cast<int>(thread_count)) {
        for (int x = 0; x < width; ++x) {
          const std::size_t i = static_cast<std::size_t>(y) * width + x;
          if (begin[i] == begin[i + 1]) continue;
          Rgb sum{0.0};
          for (int sy = 0; sy < kSamplesPerSide; ++sy) {
            for (int sx = 0; sx < kSamplesPerSide; ++sx) {
              sum += sample(i, Vec2(x + (sx + 0.5) / kSamplesPerSide, y + (sy + 0.5) / kSamplesPerSide));
            }
          }
          result.texels[i] = sum / double(kSamplesPerSide * kSamplesPerSide);
          result.covered[i] = 1;
        }
      }
    } catch (...) {
      failures[first_row] = std::current_exception();
    }
  };
  std::vector<std::thread> threads;
  for (unsigned t = 1; t < thread_count; ++t) threads.emplace_back(render_rows, t);
  render_rows(0);
  for (std::thread& thread : threads) thread.join();
  for (const std::exception_ptr& failure : failures) {
    if (failure) std::rethrow_exception(failure);
  }
  return result;
}

// Fills the gutter ring by ring from the average of filled neighbours (rings past the gutter width
// close the gap between two charts from both sides), then every texel still empty with the mean.
void dilate(LightmapImage& image, int rings, const Rgb& mean) {
  const int width = image.width, height = image.height;
  std::vector<std::uint8_t> filled = image.covered;
  for (int ring = 0; ring < rings; ++ring) {
    std::vector<std::uint8_t> next = filled;
    bool grew = false;
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * width + x;
        if (filled[i]) continue;
        Rgb sum{0.0};
        int count = 0;
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const int nx = x + dx, ny = y + dy;
            if (nx < 0 || ny < 0 || nx >= width || ny >= height) continue;
            const std::size_t n = static_cast<std::size_t>(ny) * width + nx;
            if (!filled[n]) continue;
            sum += image.texels[n];
            ++count;
          }
        }
        if (count == 0) continue;
        image.texels[i] = sum / double(count);
        next[i] = 1;
        grew = true;
      }
    }
    filled.swap(next);
    if (!grew) break;
  }
  for (std::size_t i = 0; i < filled.size(); ++i) {
    if (!filled[i]) image.texels[i] = mean;
  }
}

void write_exr(const fs::path& file, const LightmapImage& image, const std::string& object_name) {
  // EXR rows run top to bottom: the top row is v near 1.
  std::vector<float> pixels(static_cast<std::size_t>(image.width) * image.height * 3);
  for (int row = 0; row < image.height; ++row) {
    const int y = image.height - 1 - row;
    for (int x = 0; x < image.width; ++x) {
      const Rgb& value = image.texels[static_cast<std::size_t>(y) * image.width + x];
      if (!std::isfinite(value.x) || !std::isfinite(value.y) || !std::isfinite(value.z)) {
        throw NumericalError(fmt::format("lightmap of object '{}': non-finite radiosity at texel ({}, {})",
                                         object_name, x, row));
      }
      float* out = &pixels[(static_cast<std::size_t>(row) * image.width + x) * 3];
      out[0] = static_cast<float>(value.x);
      out[1] = static_cast<float>(value.y);
      out[2] = static_cast<float>(value.z);
    }
  }
  // OpenEXR directly: the writer needs nothing else, and the command line stays quick to start.
  try {
    Imf::Header header(image.width, image.height);
    header.compression() = Imf::ZIP_COMPRESSION;
    Imf::FrameBuffer frame;
    const char* channels[3] = {"R", "G", "B"};
    for (int c = 0; c < 3; ++c) {
      header.channels().insert(channels[c], Imf::Channel(Imf::FLOAT));
      frame.insert(channels[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(pixels.data() + c),
                                           3 * sizeof(float), 3 * sizeof(float) * image.width));
    }
    Imf::OutputFile output(file.string().c_str(), header);
    output.setFrameBuffer(frame);
    output.writePixels(image.height);
  } catch (const std::exception& e) {
    throw OutputError(fmt::format("{}: cannot write: {}", file.string(), e.what()));
  }
}

std::string mtl_name(const Material& material, std::size_t index) {
  std::string name = material.name;
  for (char& c : name) {
    if (std::isspace(static_cast<unsigned char>(c))) c = '_';
  }
  return name.empty() ? fmt::format("material{}", index) : name;
}

}  // namespace

LightmapAtlas build_lightmap_atlas(const Scene& scene, const LightmapOptions& options,
                                   std::vector<std::string>* warnings) {
  check_options(options);
  LightmapAtlas atlas;
  atlas.patch_uv.assign(scene.patches.size(), std::array<Vec2, 4>{});
  atlas.patch_chart.assign(scene.patches.size(), -1);
  std::set<std::string> used_files;
  for (std::size_t o = 0; o < scene.objects.size(); ++o) {
    const int object = static_cast<int>(o);
    const std::string& name = scene.objects[o].name;
    const std::vector<int> patches = object_patches(scene, object);
    double area = 0;
    for (int p : patches) area += scene.patches[p].area;
    if (patches.empty() || !(area > 0)) {
      if (warnings != nullptr) warnings->push_back(fmt::format("object '{}': no surface with area, no lightmap", name));
      continue;
    }
    ObjectLightmap lightmap;
    lightmap.object = object;
    const std::string stem = sanitised_file_stem(name, object);
    std::string unique = stem;
    for (int n = 2; used_files.count(lowercase(unique)) > 0; ++n) unique = fmt::format("{}_{}", stem, n);
    used_files.insert(lowercase(unique));
    lightmap.file = "lightmaps/" + unique + ".exr";

    bool absent = false;
    const std::string problem = uv_problem(scene, patches, &absent);
    if (problem.empty()) {
      double uv_area = 0;
      for (int p : patches) {
        const Patch& patch = scene.patches[p];
        atlas.patch_uv[p] = patch.uv;
        for (int half = 0; half < triangle_count(patch); ++half) {
          const std::array<int, 3> c = triangle_corners(half);
          uv_area += std::abs(signed_area({patch.uv[c[0]], patch.uv[c[1]], patch.uv[c[2]]}));
        }
      }
      int side = options.resolution;
      if (options.texel_density > 0) {
        side = static_cast<int>(std::ceil(options.texel_density * std::sqrt(area / uv_area)));
        if (side > kMaxLightmapSide) {
          throw OptionError(fmt::format("object '{}': texel density {} gives a {}-texel lightmap, beyond {}",
                                        name, options.texel_density, side, kMaxLightmapSide));
        }
        side = std::max(side, kMinLightmapSide);
      }
      lightmap.width = lightmap.height = side;
    } else {
      if (!absent && warnings != nullptr) {
        warnings->push_back(fmt::format("object '{}': {}, generating a lightmap atlas", name, problem));
      }
      generate_atlas(scene, patches, options, lightmap, atlas, warnings);
    }
    atlas.objects.push_back(std::move(lightmap));
  }
  return atlas;
}

void write_lightmaps(const Solution& solution, const LightmapAtlas& atlas, const fs::path& output_dir) {
  if (solution.scene == nullptr) throw NumericalError("solution has no scene");
  const Scene& scene = *solution.scene;
  if (atlas.patch_uv.size() != scene.patches.size()) {
    throw NumericalError(fmt::format("lightmap atlas has UVs for {} patches, the scene has {}",
                                     atlas.patch_uv.size(), scene.patches.size()));
  }
  std::error_code error;
  fs::create_directories(output_dir / "lightmaps", error);
  if (error) {
    throw OutputError(fmt::format("{}: cannot create the directory: {}", (output_dir / "lightmaps").string(),
                                  error.message()));
  }
  for (const ObjectLightmap& lightmap : atlas.objects) {
    const std::string& name = scene.objects.at(lightmap.object).name;
    LightmapImage image = render_object(solution, atlas, lightmap);
    Rgb mean = solution.object_mean_radiosity(lightmap.object);
    dilate(image, std::max(lightmap.gutter, kMinGutter) + 2, mean);
    write_exr(output_dir / lightmap.file, image, name);
  }
}

void write_lightmapped_obj(const Scene& scene, const LightmapAtlas& atlas, const fs::path& file) {
  if (atlas.patch_uv.size() != scene.patches.size()) {
    throw NumericalError(fmt::format("lightmap atlas has UVs for {} patches, the scene has {}",
                                     atlas.patch_uv.size(), scene.patches.size()));
  }
  fs::path mtl_file = file;
  mtl_file.replace_extension(".mtl");
  std::ofstream mtl(mtl_file);
  if (!mtl) throw OutputError(fmt::format("{}: cannot open for writing", mtl_file.string()));
  mtl << "# Materials of the lightmapped scene (the light is in the lightmaps named in the OBJ)\n";
  for (std::size_t m = 0; m < scene.materials.size(); ++m) {
    const Material& material = scene.materials[m];
    mtl << fmt::format("newmtl {}\nKd {} {} {}\n", mtl_name(material, m), material.reflectance.x,
                       material.reflectance.y, material.reflectance.z);
    if (material.is_emitter()) {
      mtl << fmt::format("Ke {} {} {}\n", material.emission.x, material.emission.y, material.emission.z);
    }
    mtl << "\n";
  }
  mtl.close();
  if (!mtl) throw OutputError(fmt::format("{}: cannot write", mtl_file.string()));

  std::ofstream obj(file);
  if (!obj) throw OutputError(fmt::format("{}: cannot open for writing", file.string()));
  obj << fmt::format("# {} with lightmap UVs\nmtllib {}\n", scene.path.empty() ? "scene" : scene.path,
                     mtl_file.filename().string());
  std::size_t vertex_base = 1, uv_base = 1;
  for (const ObjectLightmap& lightmap : atlas.objects) {
    obj << fmt::format("\no {}\n# lightmap {}\n", scene.objects.at(lightmap.object).name, lightmap.file);
    std::map<std::tuple<double, double, double>, std::size_t> vertices;
    std::map<std::pair<double, double>, std::size_t> uvs;
    std::string faces;
    int current_material = -1;
    for (std::size_t p = 0; p < scene.patches.size(); ++p) {
      const Patch& patch = scene.patches[p];
      if (patch.object != lightmap.object) continue;
      if (patch.material != current_material) {
        current_material = patch.material;
        faces += fmt::format("usemtl {}\n", mtl_name(scene.materials.at(patch.material), patch.material));
      }
      faces += "f";
      for (int c = 0; c < patch.corner_count; ++c) {
        const Vec3& position = patch.corners[c];
        const auto [vertex, new_vertex] =
            vertices.emplace(std::make_tuple(position.x, position.y, position.z), vertex_base + vertices.size());
        if (new_vertex) obj << fmt::format("v {} {} {}\n", position.x, position.y, position.z);
        const Vec2& uv = atlas.patch_uv[p][c];
        const auto [texcoord, new_uv] = uvs.emplace(std::make_pair(uv.x, uv.y), uv_base + uvs.size());
        if (new_uv) obj << fmt::format("vt {} {}\n", uv.x, uv.y);
        faces += fmt::format(" {}/{}", vertex->second, texcoord->second);
      }
      faces += "\n";
    }
    obj << faces;
    vertex_base += vertices.size();
    uv_base += uvs.size();
  }
  obj.close();
  if (!obj) throw OutputError(fmt::format("{}: cannot write", file.string()));
}

}  // namespace penumbra

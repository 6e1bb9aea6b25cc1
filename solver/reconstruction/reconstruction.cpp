#include "solver/reconstruction/reconstruction.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <optional>
#include <unordered_map>
#include <utility>

#include <fmt/format.h>

#include "solver/errors.h"
#include "solver/math/geometry.h"

namespace penumbra {
namespace {

// Patches weld only when they lie in one plane: normals within one degree.
constexpr double kWeldNormalCosine = 0.99984769515639124;  // cos(1 degree)
// Positions closer than this (relative to the scene size) are one vertex.
constexpr double kRelativeWeldTolerance = 1e-9;
// A patch is found from a probe whose normal is within 60 degrees of its own.
constexpr double kLocateNormalCosine = 0.5;
// Patches with fewer triangles are searched whole: a grid would not pay for itself.
constexpr std::size_t kTrianglesWorthAGrid = 16;
// A grid has about one cell per triangle, and at most this many a side.
constexpr int kMaxGridSide = 256;

class DisjointSets {
 public:
  explicit DisjointSets(std::size_t count) : parent_(count) {
    std::iota(parent_.begin(), parent_.end(), 0);
  }
  int find(int i) {
    while (parent_[i] != i) {
      parent_[i] = parent_[parent_[i]];
      i = parent_[i];
    }
    return i;
  }
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }

 private:
  std::vector<int> parent_;
};

bool within_tolerance(const Vec3& a, const Vec3& b, double tolerance) {
  const Vec3 d = glm::abs(a - b);
  return d.x <= tolerance && d.y <= tolerance && d.z <= tolerance;
}

// The weld group of every patch: patches sharing an input vertex (at the same position), with
// normals within one degree and the same material and object, are joined transitively.
std::vector<int> weld_groups(const Scene& scene, double tolerance) {
  struct Corner {
    int patch;
    int corner;
  };
  const std::size_t count = scene.patches.size();
  DisjointSets sets(count);
  // Per input vertex, one representative corner for each mutually unweldable kind of patch.
  std::unordered_map<int, std::vector<Corner>> representatives;
  for (std::size_t p = 0; p < count; ++p) {
    const Patch& patch = scene.patches[p];
    for (int c = 0; c < patch.corner_count; ++c) {
      const int id = patch.vertex_ids[c];
      if (id < 0) continue;
      std::vector<Corner>& corners = representatives[id];
      bool joined = false;
      for (const Corner& other : corners) {
        const Patch& q = scene.patches[other.patch];
        if (q.material == patch.material && q.object == patch.object &&
            glm::dot(q.normal, patch.normal) >= kWeldNormalCosine &&
            within_tolerance(q.corners[other.corner], patch.corners[c], tolerance)) {
          sets.unite(static_cast<int>(p), other.patch);
          joined = true;
          break;
        }
      }
      if (!joined) corners.push_back({static_cast<int>(p), c});
    }
  }
  std::vector<int> group(count);
  for (std::size_t p = 0; p < count; ++p) group[p] = sets.find(static_cast<int>(p));
  return group;
}

// Vertices keyed by weld group and quantised position. Cells are four tolerances wide and a lookup
// also visits the neighbouring cell along any coordinate that lies within a tolerance of a cell
// boundary, so two positions within the tolerance always meet, whichever side of a boundary they
// fall on. Open addressing keeps the million-vertex case in a few flat arrays.
class VertexWelder {
 public:
  VertexWelder(const Vec3& origin, double tolerance, std::size_t expected)
      : origin_(origin), cell_(4.0 * tolerance) {
    std::size_t capacity = 16;
    while (capacity < 2 * expected) capacity *= 2;
    slots_.assign(capacity, Slot{});
  }

  // The vertex at this position in this group, or -1.
  int find(int group, const Vec3& position) const {
    const Vec3 scaled = (position - origin_) / cell_;
    std::array<std::array<std::int32_t, 2>, 3> candidates{};
    std::array<int, 3> candidate_count{};
    for (int axis = 0; axis < 3; ++axis) {
      const std::int32_t nearest = quantise(scaled[axis]);
      const double offset = scaled[axis] - static_cast<double>(nearest);
      candidates[axis][0] = nearest;
      candidate_count[axis] = 1;
      if (offset > 0.25) candidates[axis][candidate_count[axis]++] = nearest + 1;
      if (offset < -0.25) candidates[axis][candidate_count[axis]++] = nearest - 1;
    }
    for (int i = 0; i < candidate_count[0]; ++i) {
      for (int j = 0; j < candidate_count[1]; ++j) {
        for (int k = 0; k < candidate_count[2]; ++k) {
          const int vertex = find_key({group, candidates[0][i], candidates[1][j], candidates[2][k]});
          if (vertex >= 0) return vertex;
        }
      }
    }
    return -1;
  }

  void insert(int group, const Vec3& position, int vertex) {
    if (2 * (size_ + 1) > slots_.size()) grow();
    const Vec3 scaled = (position - origin_) / cell_;
    place({group, quantise(scaled.x), quantise(scaled.y), quantise(scaled.z)}, vertex);
    ++size_;
  }

 private:
  struct Key {
    int group;
    std::int32_t x, y, z;
    bool operator==(const Key& o) const { return group == o.group && x == o.x && y == o.y && z == o.z; }
  };
  struct Slot {
    Key key{};
    int vertex = -1;
  };

  // Positions lie within the box from the origin, at most 1/kRelativeWeldTolerance tolerances wide.
  static std::int32_t quantise(double scaled) { return static_cast<std::int32_t>(std::floor(scaled + 0.5)); }

  static std::uint64_t hash(const Key& k) {
    std::uint64_t h = static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.group));
    for (std::int32_t v : {k.x, k.y, k.z}) {
      h = (h ^ static_cast<std::uint32_t>(v)) * 0x9E3779B97F4A7C15ull;
      h ^= h >> 29;
    }
    return h * 0xBF58476D1CE4E5B9ull ^ (h >> 32);
  }

  int find_key(const Key& key) const {
    const std::size_t mask = slots_.size() - 1;
    for (std::size_t i = hash(key) & mask;; i = (i + 1) & mask) {
      if (slots_[i].vertex < 0) return -1;
      if (slots_[i].key == key) return slots_[i].vertex;
    }
  }

  void place(const Key& key, int vertex) {
    const std::size_t mask = slots_.size() - 1;
    std::size_t i = hash(key) & mask;
    while (slots_[i].vertex >= 0) i = (i + 1) & mask;
    slots_[i] = Slot{key, vertex};
  }

  void grow() {
    std::vector<Slot> old(2 * slots_.size(), Slot{});
    old.swap(slots_);
    for (const Slot& slot : old) {
      if (slot.vertex >= 0) place(slot.key, slot.vertex);
    }
  }

  Vec3 origin_;
  double cell_;
  std::vector<Slot> slots_;
  std::size_t size_ = 0;
};

// Appends, in order from a to b, the vertices of the weld group lying strictly inside the edge.
// Leaves come from midpoint subdivision, so every vertex inside a leaf edge sits at a dyadic point of
// it and the midpoint is occupied whenever anything inside is: walking midpoints finds them all.
void append_edge_interior(const VertexWelder& welder, const std::vector<Vec3>& positions, int group,
                          int from, int to, double min_length, std::vector<int>& ring) {
  const Vec3& a = positions[from];
  const Vec3& b = positions[to];
  if (glm::length(b - a) <= min_length) return;
  const int middle = welder.find(group, 0.5 * (a + b));
  if (middle < 0 || middle == from || middle == to) return;
  append_edge_interior(welder, positions, group, from, middle, min_length, ring);
  ring.push_back(middle);
  append_edge_interior(welder, positions, group, middle, to, min_length, ring);
}

bool is_finite(const Vec3& c) { return std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z); }

void check_leaf_ranges(const Scene& scene, const std::vector<Leaf>& leaves,
                       const std::vector<std::size_t>& patch_leaf_begin) {
  if (patch_leaf_begin.size() != scene.patches.size() + 1 || patch_leaf_begin.front() != 0 ||
      patch_leaf_begin.back() != leaves.size() ||
      !std::is_sorted(patch_leaf_begin.begin(), patch_leaf_begin.end())) {
    throw Error(fmt::format("conforming mesh: leaf ranges ({} entries) do not cover {} leaves of {} patches",
                            patch_leaf_begin.size(), leaves.size(), scene.patches.size()));
  }
}

// Closest point of triangle abc to p (Ericson, Real-Time Collision Detection 5.1.5), as barycentric
// weights of a, b and c; `inside` when p projects into the triangle's interior.
struct TrianglePoint {
  Vec3 weights;
  double distance_squared;
  bool inside;
};

TrianglePoint closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const auto result = [&](double u, double v, double w, bool inside) {
    const Vec3 q = u * a + v * b + w * c;
    return TrianglePoint{Vec3(u, v, w), glm::dot(p - q, p - q), inside};
  };
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return result(1, 0, 0, false);
  const Vec3 bp = p - b;
  const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return result(0, 1, 0, false);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return result(1 - v, v, 0, false);
  }
  const Vec3 cp = p - c;
  const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return result(0, 0, 1, false);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return result(1 - w, 0, w, false);
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return result(0, 1 - w, w, false);
  }
  const double denominator = 1.0 / (va + vb + vc);
  const double v = vb * denominator, w = vc * denominator;
  return result(1 - v - w, v, w, true);
}

// The triangle radiosity_at interpolates over, as triangles are visited in increasing order: the
// first whose interior the point projects into, else the first nearest.
class NearestTriangle {
 public:
  explicit NearestTriangle(std::size_t first) : triangle_(first) {}

  // True when the point projects into the triangle: no later triangle can replace it.
  bool visit(const ConformingMesh& mesh, const Vec3& point, std::size_t t) {
    const std::array<int, 3>& tri = mesh.triangles[t];
    const TrianglePoint candidate = closest_point_on_triangle(point, mesh.positions[tri[0]],
                                                              mesh.positions[tri[1]], mesh.positions[tri[2]]);
    if (candidate.inside || candidate.distance_squared < best_.distance_squared) {
      best_ = candidate;
      triangle_ = t;
    }
    return candidate.inside;
  }

  double distance_squared() const { return best_.distance_squared; }

  Rgb radiosity(const ConformingMesh& mesh) const {
    const std::array<int, 3>& tri = mesh.triangles[triangle_];
    return best_.weights.x * mesh.radiosity[tri[0]] + best_.weights.y * mesh.radiosity[tri[1]] +
           best_.weights.z * mesh.radiosity[tri[2]];
  }

 private:
  TrianglePoint best_{Vec3(0.0), std::numeric_limits<double>::infinity(), false};
  std::size_t triangle_;
};

// The grid of one patch's triangles [begin, end), or nothing when some triangle leaves the patch's
// plane so far that no point could rely on its cell. Padding: a triangle binned elsewhere lies more
// than `padding` beyond a point's cell, so it is farther than that from the point, and the point,
// within max_height of the plane, cannot project into it across the small tilt of the triangles.
std::optional<PatchTriangleGrid> grid_of_patch(const ConformingMesh& mesh, const Patch& patch, std::size_t begin,
                                               std::size_t end) {
  PatchTriangleGrid grid;
  grid.origin = patch.corners[0];
  grid.normal = patch.normal;
  const Vec3 reference = std::abs(patch.normal.x) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
  grid.tangent = glm::normalize(glm::cross(reference, patch.normal));
  grid.bitangent = glm::cross(patch.normal, grid.tangent);
  const auto project = [&](const Vec3& p) {
    return Vec2(glm::dot(p - grid.origin, grid.tangent), glm::dot(p - grid.origin, grid.bitangent));
  };

  // Each triangle's bounds in the plane, lower and upper corner.
  std::vector<std::pair<Vec2, Vec2>> bounds;
  bounds.reserve(end - begin);
  Vec2 low(std::numeric_limits<double>::infinity()), high(-std::numeric_limits<double>::infinity());
  double coordinate_scale = 0, off_plane = 0, tilt = 0, thinness = 0;
  for (std::size_t t = begin; t < end; ++t) {
    const std::array<int, 3>& tri = mesh.triangles[t];
    const Vec3& a = mesh.positions[tri[0]];
    const Vec3& b = mesh.positions[tri[1]];
    const Vec3& c = mesh.positions[tri[2]];
    const Vec2 pa = project(a), pb = project(b), pc = project(c);
    bounds.emplace_back(glm::min(pa, glm::min(pb, pc)), glm::max(pa, glm::max(pb, pc)));
    low = glm::min(low, bounds.back().first);
    high = glm::max(high, bounds.back().second);
    for (const Vec3* p : {&a, &b, &c}) {
      coordinate_scale = std::max(coordinate_scale, glm::length(*p));
      off_plane = std::max(off_plane, std::abs(glm::dot(*p - grid.origin, grid.normal)));
    }
    const Vec3 twice_area = glm::cross(b - a, c - a);
    const double twice_area_length = glm::length(twice_area);
    const double cosine = glm::dot(twice_area, grid.normal) / twice_area_length;
    if (!(cosine >= 0.5)) return std::nullopt;
    tilt = std::max(tilt, glm::length(glm::cross(twice_area, grid.normal)) / twice_area_length / cosine);
    const double longest_squared = std::max({glm::dot(b - a, b - a), glm::dot(c - b, c - b), glm::dot(a - c, a - c)});
    thinness = std::max(thinness, longest_squared / twice_area_length);
  }
  const Vec2 extent = high - low;
  const double reach = std::max(extent.x, extent.y) + coordinate_scale;
  // Far beyond the rounding of the tests, which grows with the coordinates and with thin triangles.
  grid.padding = reach * std::max(1e-9, 1e-13 * thinness);
  grid.max_height = tilt > 0 ? std::min(reach, 0.25 * grid.padding / tilt - off_plane) : reach;
  if (!(grid.max_height >= 0)) return std::nullopt;

  grid.side = std::clamp(static_cast<int>(std::sqrt(static_cast<double>(end - begin))), 1, kMaxGridSide);
  grid.low = low;
  grid.cell = glm::max(extent / double(grid.side), Vec2(std::numeric_limits<double>::min()));
  const auto cell_of = [&](const Vec2& p) {
    const Vec2 position = glm::clamp((p - grid.low) / grid.cell, Vec2(0.0), Vec2(grid.side - 1.0));
    return glm::ivec2(static_cast<int>(position.x), static_cast<int>(position.y));
  };
  // The padded bounds' cells of every triangle: the first and last cell of each, in order.
  std::vector<std::pair<glm::ivec2, glm::ivec2>> ranges;
  ranges.reserve(bounds.size());
  for (const auto& [lower, upper] : bounds) {
    ranges.emplace_back(cell_of(lower - grid.padding), cell_of(upper + grid.padding));
  }
  const std::size_t cells = static_cast<std::size_t>(grid.side) * grid.side;
  grid.cell_begin.assign(cells + 1, 0);
  for (const auto& [first, last] : ranges) {
    for (int y = first.y; y <= last.y; ++y) {
      for (int x = first.x; x <= last.x; ++x) ++grid.cell_begin[static_cast<std::size_t>(y) * grid.side + x + 1];
    }
  }
  std::partial_sum(grid.cell_begin.begin(), grid.cell_begin.end(), grid.cell_begin.begin());
  grid.cell_triangles.resize(grid.cell_begin.back());
  std::vector<std::size_t> cursor(grid.cell_begin.begin(), grid.cell_begin.end() - 1);
  for (std::size_t t = begin; t < end; ++t) {
    const auto& [first, last] = ranges[t - begin];
    for (int y = first.y; y <= last.y; ++y) {
      for (int x = first.x; x <= last.x; ++x) {
        grid.cell_triangles[cursor[static_cast<std::size_t>(y) * grid.side + x]++] = static_cast<int>(t);
      }
    }
  }
  return grid;
}

// The search of the point's cell, when it is sure to end where a search of every triangle would:
// the point projects into a triangle of the cell, or lies nearer to one than the cell's padded
// border, beyond which every other triangle lies. Points on the grid's edge belong to its outer
// cells up to a quarter of the padding outside; nothing for points farther off the grid or the plane.
std::optional<NearestTriangle> search_cell(const ConformingMesh& mesh, const PatchTriangleGrid& grid,
                                           const Vec3& point, std::size_t first) {
  const Vec3 offset = point - grid.origin;
  if (!(std::abs(glm::dot(offset, grid.normal)) <= grid.max_height)) return std::nullopt;
  const Vec2 q(glm::dot(offset, grid.tangent), glm::dot(offset, grid.bitangent));
  const Vec2 position = (q - grid.low) / grid.cell;
  const Vec2 slack = 0.25 * grid.padding / grid.cell;
  if (!(position.x >= -slack.x && position.y >= -slack.y && position.x <= grid.side + slack.x &&
        position.y <= grid.side + slack.y)) {
    return std::nullopt;
  }
  const glm::ivec2 cell(std::clamp(static_cast<int>(std::floor(position.x)), 0, grid.side - 1),
                        std::clamp(static_cast<int>(std::floor(position.y)), 0, grid.side - 1));
  const Vec2 cell_low = grid.low + Vec2(cell) * grid.cell;
  const Vec2 below = q - cell_low, above = cell_low + grid.cell - q;
  // Outside its cell by at most the slack, the point is still more than half the padding from
  // every triangle binned elsewhere.
  const double border = std::max(std::min({below.x, below.y, above.x, above.y}), 0.0) + 0.5 * grid.padding;
  NearestTriangle nearest(first);
  const std::size_t index = static_cast<std::size_t>(cell.y) * grid.side + cell.x;
  for (std::size_t k = grid.cell_begin[index]; k < grid.cell_begin[index + 1]; ++k) {
    if (nearest.visit(mesh, point, static_cast<std::size_t>(grid.cell_triangles[k]))) return nearest;
  }
  if (nearest.distance_squared() < border * border) return nearest;
  return std::nullopt;
}

// Distance from a point of a patch's plane to the patch (0 inside it).
double distance_in_plane_to_patch(const Vec3& q, const Patch& patch) {
  bool inside = true;
  double nearest = std::numeric_limits<double>::infinity();
  for (int i = 0; i < patch.corner_count; ++i) {
    const Vec3& a = patch.corners[i];
    const Vec3& b = patch.corners[(i + 1) % patch.corner_count];
    const Vec3 edge = b - a;
    if (glm::dot(glm::cross(edge, q - a), patch.normal) < 0) inside = false;
    const double length_squared = glm::dot(edge, edge);
    const double t = length_squared > 0 ? std::clamp(glm::dot(q - a, edge) / length_squared, 0.0, 1.0) : 0.0;
    nearest = std::min(nearest, glm::length(q - (a + t * edge)));
  }
  return inside ? 0.0 : nearest;
}

}  // namespace

ConformingMesh build_conforming_mesh(const Scene& scene, const std::vector<Leaf>& leaves,
                                     const std::vector<std::size_t>& patch_leaf_begin) {
  check_leaf_ranges(scene, leaves, patch_leaf_begin);
  Vec3 low(std::numeric_limits<double>::max()), high(-std::numeric_limits<double>::max());
  for (std::size_t i = 0; i < leaves.size(); ++i) {
    const Leaf& leaf = leaves[i];
    if (leaf.corner_count != 3 && leaf.corner_count != 4) {
      throw Error(fmt::format("conforming mesh: leaf {} of patch {} has {} corners", i, leaf.patch, leaf.corner_count));
    }
    if (!is_finite(leaf.radiosity)) {
      throw NumericalError(fmt::format("conforming mesh: leaf {} of patch {} has radiosity ({}, {}, {})", i,
                                       leaf.patch, leaf.radiosity.x, leaf.radiosity.y, leaf.radiosity.z));
    }
    for (int c = 0; c < leaf.corner_count; ++c) {
      if (!is_finite(leaf.corners[c])) {
        throw NumericalError(fmt::format("conforming mesh: leaf {} of patch {} has a corner that is not finite", i,
                                         leaf.patch));
      }
      low = glm::min(low, leaf.corners[c]);
      high = glm::max(high, leaf.corners[c]);
    }
  }
  if (leaves.empty()) low = high = Vec3(0.0);
  const double extent = std::max({scene.size(), glm::length(high - low), std::numeric_limits<double>::min()});
  const double tolerance = kRelativeWeldTolerance * extent;
  const std::vector<int> group = weld_groups(scene, tolerance);

  ConformingMesh mesh;
  VertexWelder welder(low, tolerance, leaves.size() + leaves.size() / 4);
  mesh.positions.reserve(leaves.size() * 2);
  mesh.vertex_patch.reserve(leaves.size() * 2);

  // Every leaf corner becomes a vertex of its weld group.
  std::vector<std::array<int, 4>> corner_vertex(leaves.size());
  for (std::size_t p = 0; p < scene.patches.size(); ++p) {
    for (std::size_t i = patch_leaf_begin[p]; i < patch_leaf_begin[p + 1]; ++i) {
      const Leaf& leaf = leaves[i];
      for (int c = 0; c < leaf.corner_count; ++c) {
        int vertex = welder.find(group[p], leaf.corners[c]);
        if (vertex < 0) {
          vertex = static_cast<int>(mesh.positions.size());
          welder.insert(group[p], leaf.corners[c], vertex);
          mesh.positions.push_back(leaf.corners[c]);
          mesh.vertex_patch.push_back(static_cast<int>(p));
        }
        corner_vertex[i][c] = vertex;
      }
    }
  }

  // Each leaf's outline, with the hanging vertices of its neighbours, is triangulated and lends its
  // radiosity, weighted by area, to every vertex on it.
  std::vector<Rgb> weighted_radiosity(mesh.positions.size(), Rgb(0.0));
  std::vector<double> weight(mesh.positions.size(), 0.0);
  mesh.patch_triangle_begin.reserve(scene.patches.size() + 1);
  std::vector<int> ring;
  const auto add_triangle = [&](int a, int b, int c, int p) {
    mesh.triangles.push_back({a, b, c});
    mesh.triangle_patch.push_back(p);
  };
  for (std::size_t p = 0; p < scene.patches.size(); ++p) {
    const int patch = static_cast<int>(p);
    mesh.patch_triangle_begin.push_back(mesh.triangles.size());
    for (std::size_t i = patch_leaf_begin[p]; i < patch_leaf_begin[p + 1]; ++i) {
      const Leaf& leaf = leaves[i];
      const int n = leaf.corner_count;
      ring.clear();
      std::array<std::size_t, 4> corner_position{};
      std::array<bool, 4> edge_has_hanging{};
      bool collapsed = false;
      for (int c = 0; c < n; ++c) {
        const int from = corner_vertex[i][c], to = corner_vertex[i][(c + 1) % n];
        collapsed = collapsed || from == to;
        corner_position[c] = ring.size();
        ring.push_back(from);
        append_edge_interior(welder, mesh.positions, group[p], from, to, 2 * tolerance, ring);
        edge_has_hanging[c] = ring.size() > corner_position[c] + 1;
      }
      const double area = leaf.area > 0 ? leaf.area : polygon_area(leaf.corners, n);
      const Rgb radiosity = glm::max(leaf.radiosity, Rgb(0.0));
      for (int vertex : ring) {
        weighted_radiosity[vertex] += area * radiosity;
        weight[vertex] += area;
      }
      if (polygon_area(leaf.corners, n) <= tolerance * tolerance) continue;

      // A fan from a corner whose two edges carry no hanging vertex has no collinear triangle.
      int fan_corner = -1;
      for (int c = 0; c < n && !collapsed; ++c) {
        if (!edge_has_hanging[c] && !edge_has_hanging[(c + n - 1) % n]) {
          fan_corner = c;
          break;
        }
      }
      const std::size_t size = ring.size();
      if (fan_corner >= 0) {
        const std::size_t start = corner_position[fan_corner];
        for (std::size_t k = 1; k + 1 < size; ++k) {
          add_triangle(ring[start], ring[(start + k) % size], ring[(start + k + 1) % size], patch);
        }
        continue;
      }
      // Otherwise fan from the leaf's centre, where the leaf's own value is the right estimate.
      Vec3 centre{0.0};
      for (int c = 0; c < n; ++c) centre += leaf.corners[c];
      const int centre_vertex = static_cast<int>(mesh.positions.size());
      mesh.positions.push_back(centre / static_cast<double>(n));
      mesh.vertex_patch.push_back(patch);
      weighted_radiosity.push_back(radiosity);
      weight.push_back(1.0);
      for (std::size_t k = 0; k < size; ++k) {
        const int a = ring[k], b = ring[(k + 1) % size];
        if (a != b) add_triangle(centre_vertex, a, b, patch);
      }
    }
  }
  mesh.patch_triangle_begin.push_back(mesh.triangles.size());

  mesh.radiosity.resize(mesh.positions.size());
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    mesh.radiosity[v] = weight[v] > 0 ? glm::max(weighted_radiosity[v] / weight[v], Rgb(0.0)) : Rgb(0.0);
  }
  index_patch_triangles(scene, mesh);
  return mesh;
}

void index_patch_triangles(const Scene& scene, ConformingMesh& mesh) {
  if (mesh.patch_triangle_begin.size() != scene.patches.size() + 1 ||
      mesh.patch_triangle_begin.back() != mesh.triangles.size() ||
      !std::is_sorted(mesh.patch_triangle_begin.begin(), mesh.patch_triangle_begin.end())) {
    throw Error(fmt::format("conforming mesh: triangle ranges ({} entries) do not cover {} triangles of {} patches",
                            mesh.patch_triangle_begin.size(), mesh.triangles.size(), scene.patches.size()));
  }
  mesh.patch_grid.assign(scene.patches.size(), -1);
  mesh.grids.clear();
  for (std::size_t p = 0; p < scene.patches.size(); ++p) {
    const std::size_t begin = mesh.patch_triangle_begin[p], end = mesh.patch_triangle_begin[p + 1];
    if (end - begin < kTrianglesWorthAGrid) continue;
    std::optional<PatchTriangleGrid> grid = grid_of_patch(mesh, scene.patches[p], begin, end);
    if (!grid) continue;
    mesh.patch_grid[p] = static_cast<int>(mesh.grids.size());
    mesh.grids.push_back(std::move(*grid));
  }
}

Rgb radiosity_at(const ConformingMesh& mesh, int patch, const Vec3& point) {
  if (patch < 0 || static_cast<std::size_t>(patch) + 1 >= mesh.patch_triangle_begin.size()) {
    throw Error(fmt::format("radiosity_at: patch {} is not in the mesh", patch));
  }
  const std::size_t begin = mesh.patch_triangle_begin[patch], end = mesh.patch_triangle_begin[patch + 1];
  if (begin == end) throw Error(fmt::format("radiosity_at: patch {} has no triangles", patch));
  const int grid = static_cast<std::size_t>(patch) < mesh.patch_grid.size() ? mesh.patch_grid[patch] : -1;
  if (grid >= static_cast<int>(mesh.grids.size())) {
    throw Error(fmt::format("radiosity_at: patch {} names grid {} of {}", patch, grid, mesh.grids.size()));
  }
  if (grid >= 0) {
    if (const std::optional<NearestTriangle> found = search_cell(mesh, mesh.grids[grid], point, begin)) {
      return found->radiosity(mesh);
    }
  }
  NearestTriangle nearest(begin);
  for (std::size_t t = begin; t < end; ++t) {
    if (nearest.visit(mesh, point, t)) break;
  }
  return nearest.radiosity(mesh);
}

std::optional<int> locate_patch(const Scene& scene, const Vec3& point, const Vec3& normal,
                                double max_distance) {
  const double normal_length = glm::length(normal);
  if (!(normal_length > 0)) return std::nullopt;
  const Vec3 direction = normal / normal_length;
  std::optional<int> nearest;
  double nearest_distance_squared = std::numeric_limits<double>::infinity();
  for (std::size_t p = 0; p < scene.patches.size(); ++p) {
    const Patch& patch = scene.patches[p];
    if (glm::dot(direction, patch.normal) < kLocateNormalCosine) continue;
    const double height = glm::dot(point - patch.corners[0], patch.normal);
    if (std::abs(height) > max_distance) continue;
    const double outside = distance_in_plane_to_patch(point - height * patch.normal, patch);
    if (outside > max_distance) continue;
    const double distance_squared = height * height + outside * outside;
    if (distance_squared < nearest_distance_squared) {
      nearest_distance_squared = distance_squared;
      nearest = static_cast<int>(p);
    }
  }
  return nearest;
}

}  // namespace penumbra

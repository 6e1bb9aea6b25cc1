#include "solver/hierarchy/cluster_tree.h"

#include <algorithm>
#include <numeric>

namespace penumbra {

Box patch_box(const Patch& p) {
  Box b{p.corners[0], p.corners[0]};
  for (int i = 1; i < p.corner_count; ++i) {
    b.lo = glm::min(b.lo, p.corners[i]);
    b.hi = glm::max(b.hi, p.corners[i]);
  }
  return b;
}

ClusterTree::ClusterTree(const Scene& scene) : scene_(scene) {
  const int n = static_cast<int>(scene.patches.size());
  patches_.resize(n);
  std::iota(patches_.begin(), patches_.end(), 0);
  leaf_of_.assign(n, -1);
  if (n == 0) return;
  nodes_.reserve(2 * static_cast<std::size_t>(n) - 1);
  std::vector<Vec3> centroids(n);
  for (int p = 0; p < n; ++p) centroids[p] = scene.patches[p].centroid();
  build(0, n, -1, centroids);
  area_before_.resize(n + 1, 0.0);
  for (int i = 0; i < n; ++i) area_before_[i + 1] = area_before_[i] + scene.patches[patches_[i]].area;
}

int ClusterTree::patch_at(int n, double t) const {
  const ClusterNode& node = nodes_[n];
  const double target = area_before_[node.first] + t * node.area;
  const auto begin = area_before_.begin() + node.first + 1, end = area_before_.begin() + node.first + node.count;
  return patches_[std::upper_bound(begin, end, target) - area_before_.begin() - 1];
}

int ClusterTree::build(int first, int count, int parent, std::vector<Vec3>& centroids) {
  const int index = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  {
    ClusterNode& node = nodes_.back();
    node.first = first;
    node.count = count;
    node.parent = parent;
    node.box = patch_box(scene_.patches[patches_[first]]);
    for (int i = first; i < first + count; ++i) {
      const Patch& p = scene_.patches[patches_[i]];
      const Box b = patch_box(p);
      node.box.lo = glm::min(node.box.lo, b.lo);
      node.box.hi = glm::max(node.box.hi, b.hi);
      node.area += p.area;
      node.centroid += p.area * centroids[patches_[i]];
    }
    node.centroid = node.area > 0 ? node.centroid / node.area : 0.5 * (node.box.lo + node.box.hi);
    node.centre = 0.5 * (node.box.lo + node.box.hi);
    node.radius = 0.5 * glm::length(node.box.hi - node.box.lo);
  }
  if (count == 1) {
    leaf_of_[patches_[first]] = index;
    return index;
  }
  Vec3 lo = centroids[patches_[first]], hi = lo;
  for (int i = first; i < first + count; ++i) {
    lo = glm::min(lo, centroids[patches_[i]]);
    hi = glm::max(hi, centroids[patches_[i]]);
  }
  const Vec3 extent = hi - lo;
  const int axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : extent.y >= extent.z ? 1 : 2;
  const int half = count / 2;
  auto begin = patches_.begin() + first;
  std::nth_element(begin, begin + half, begin + count, [&](int a, int b) {
    const double ca = centroids[a][axis], cb = centroids[b][axis];
    return ca < cb || (ca == cb && a < b);
  });
  const int left = build(first, half, index, centroids);
  const int right = build(first + half, count - half, index, centroids);
  nodes_[index].children[0] = left;
  nodes_[index].children[1] = right;
  return index;
}

}  // namespace penumbra

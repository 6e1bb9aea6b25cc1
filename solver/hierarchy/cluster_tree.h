// The clusters: a binary bounding-volume hierarchy over the scene's patches (Smits, Arvo & Greenberg
// 1994; Sillion 1995). Its inner nodes are the clusters that far-apart groups of surfaces exchange
// light through; its leaves are the patches, whose element trees continue below. It is also the
// spatial index the refinement asks which patches lie inside a box.
#pragma once

#include <vector>

#include "solver/refinement/box_overlaps.h"
#include "solver/scene/scene.h"

namespace penumbra {

struct ClusterNode {
  Box box;               // of its patches' corners
  Vec3 centre{0.0};      // of the box
  double radius = 0;     // half the box's diagonal: a sphere about centre that holds every patch
  double area = 0;       // of its patches
  Vec3 centroid{0.0};    // of its patches, area-weighted: where a far receiver sees its light come from
  int first = 0;         // its patches are ClusterTree::patches()[first, first + count)
  int count = 0;
  int children[2] = {-1, -1};  // node indices; -1 for a leaf, which holds exactly one patch
  int parent = -1;
  bool is_leaf() const { return children[0] < 0; }
};

class ClusterTree {
 public:
  // Splits at the median patch along the longest axis of the centroids' box, ties by patch index:
  // the same tree for the same scene, whatever the thread count.
  explicit ClusterTree(const Scene& scene);

  static constexpr int kRoot = 0;
  const std::vector<ClusterNode>& nodes() const { return nodes_; }
  const ClusterNode& node(int n) const { return nodes_[n]; }
  const std::vector<int>& patches() const { return patches_; }  // in tree order
  int leaf_of(int patch) const { return leaf_of_[patch]; }
  // The patch under node n at area fraction t in [0, 1) of the node's area: area-weighted sampling.
  int patch_at(int n, double t) const;

  // Calls visit(patch) for every patch whose box overlaps `box` (closed boxes), in tree order.
  template <class Visit>
  void for_each_patch_in(const Box& box, Visit&& visit) const {
    if (nodes_.empty()) return;
    int stack[128];
    int top = 0;
    stack[top++] = kRoot;
    while (top > 0) {
      const ClusterNode& n = nodes_[stack[--top]];
      if (!boxes_overlap(n.box, box)) continue;
      if (n.is_leaf()) {
        visit(patches_[n.first]);
      } else {
        stack[top++] = n.children[1];
        stack[top++] = n.children[0];
      }
    }
  }

 private:
  int build(int first, int count, int parent, std::vector<Vec3>& centroids);

  const Scene& scene_;
  std::vector<ClusterNode> nodes_;
  std::vector<int> patches_;
  std::vector<int> leaf_of_;
  std::vector<double> area_before_;  // per position in patches_: the area of the patches before it
};

// The box of a patch's corners.
Box patch_box(const Patch& p);

}  // namespace penumbra

// Shaft culling (Haines & Wallace 1994, "Shaft culling for efficient ray-cast radiosity"): whether any
// patch can block a segment between two polygons. The shaft is the convex hull of both polygons'
// corners, each lifted off its surface as the visibility oracle lifts its rays' ends, so it holds every
// ray the oracle casts between them. A patch that a plane separates from the hull blocks none of them.
#pragma once

#include <array>
#include <vector>

#include "solver/hierarchy/cluster_tree.h"
#include "solver/refinement/box_overlaps.h"
#include "solver/scene/scene.h"

namespace penumbra {

class Shaft {
 public:
  // lift: how far the oracle lifts ray ends off their surfaces along the normals (scene units).
  // tolerance: how far a patch may reach into the hull and still count as outside, in scene units: it
  // absorbs the rounding of corners that touch (a wall standing on the floor), far below what rays resolve.
  Shaft(const std::array<Vec3, 4>& a, int a_count, const Vec3& a_normal, const std::array<Vec3, 4>& b, int b_count,
        const Vec3& b_normal, double lift, double tolerance);

  // False only where a plane separates the convex polygon from the hull (the polygon touching it, within
  // the tolerance, from outside): then no segment inside the hull crosses the polygon, only touches it.
  bool may_meet(const Patch& p) const { return may_meet(p.corners, p.corner_count, p.normal); }
  bool may_meet(const std::array<Vec3, 4>& corners, int count, const Vec3& normal) const {
    find_faces();
    return look(corners, count, normal) != Look::outside;
  }

  // may_meet in steps, so that a search can put off the faces, which cost more than all else: a look tries
  // the polygon's own plane, the box and the planes found so far (outside), then, until the faces are
  // found, segments inside the hull (meets: one crosses the polygon). Both polygons' planes are found at
  // once, the faces on demand; once they are, what a look leaves undecided may meet the shaft.
  enum class Look { outside, meets, undecided };
  Look look(const Patch& p) const { return look(p.corners, p.corner_count, p.normal); }
  Look look(const std::array<Vec3, 4>& corners, int count, const Vec3& normal) const;
  void find_faces() const;
  bool has_faces() const { return faces_found_; }

  // Whether the box lies outside the shaft's box or outside one of the planes tried so far: then no patch
  // within it can meet the shaft.
  bool box_outside(const Box& b) const;

 private:
  struct Plane {
    Vec3 normal;
    double offset;  // the hull lies where dot(normal, x) <= offset
  };
  // Both polygons' planes, each way, and the hull's faces through an edge of one polygon and a corner of
  // the other: every face of the hull that is not a polygon's own plane is one of these.
  static constexpr int kMaxPlanes = 4 + 2 * 4 * 4;

  bool outside(const Plane& plane, const std::array<Vec3, 4>& corners, int count) const;
  bool crosses_probe(const std::array<Vec3, 4>& corners, int count, const Vec3& normal) const;
  void add_plane(const Vec3& normal) const;
  void add_faces_through_edges(int first, int count, int other_first, int other_count) const;

  std::array<Vec3, 8> points_;  // [0, a_count_) the first polygon's, lifted, then the second's
  int a_count_, point_count_;
  Vec3 a_centre_, b_centre_;
  Box box_;
  double tolerance_;
  // Found on demand (find_faces), by a search that holds the shaft const.
  mutable std::array<Plane, kMaxPlanes> planes_;  // [0, plane_count_) hold planes
  mutable int plane_count_ = 0;
  mutable bool faces_found_ = false;
};

struct ShaftSearch {
  std::vector<int> nodes;  // cluster nodes that may hold a patch in the shaft; empty where it holds none
  int found = -1;          // the patch found in the shaft, nodes[0]'s; -1 where the search stopped before
};

// Searches the cluster tree for a patch the shaft may hold, within a budget of visits, from the parent
// pair's answer (null: from the root). Its nodes are what the pairs under the shaft's two polygons search
// in turn (their shafts lie in it): the leaf found first, then every node not yet ruled out.
ShaftSearch search_shaft(const Shaft& shaft, const ClusterTree& tree, const Scene& scene, const ShaftSearch* parent);

}  // namespace penumbra

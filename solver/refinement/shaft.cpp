#include "solver/refinement/shaft.h"

#include <algorithm>
#include <cmath>

namespace penumbra {

Shaft::Shaft(const std::array<Vec3, 4>& a, int a_count, const Vec3& a_normal, const std::array<Vec3, 4>& b,
             int b_count, const Vec3& b_normal, double lift, double tolerance)
    : a_count_(a_count), point_count_(a_count + b_count), tolerance_(tolerance) {
  for (int i = 0; i < a_count; ++i) points_[i] = a[i] + lift * a_normal;
  for (int i = 0; i < b_count; ++i) points_[a_count + i] = b[i] + lift * b_normal;
  a_centre_ = b_centre_ = Vec3(0.0);
  for (int i = 0; i < a_count; ++i) a_centre_ += points_[i] / double(a_count);
  for (int i = 0; i < b_count; ++i) b_centre_ += points_[a_count + i] / double(b_count);
  box_ = {points_[0], points_[0]};
  for (int i = 1; i < point_count_; ++i) {
    box_.lo = glm::min(box_.lo, points_[i]);
    box_.hi = glm::max(box_.hi, points_[i]);
  }
  for (const Vec3& normal : {a_normal, b_normal}) {
    double lo = HUGE_VAL, hi = -HUGE_VAL;
    for (int i = 0; i < point_count_; ++i) {
      const double height = glm::dot(normal, points_[i]);
      lo = std::min(lo, height);
      hi = std::max(hi, height);
    }
    planes_[plane_count_++] = {normal, hi};
    planes_[plane_count_++] = {-normal, -lo};
  }
}

// Any direction bounds the hull by its furthest point along it; directions already held are skipped.
void Shaft::add_plane(const Vec3& normal) const {
  for (int p = 0; p < plane_count_; ++p)
    if (glm::dot(planes_[p].normal, normal) > 1 - 1e-12) return;
  double offset = -HUGE_VAL;
  for (int i = 0; i < point_count_; ++i) offset = std::max(offset, glm::dot(normal, points_[i]));
  planes_[plane_count_++] = {normal, offset};
}

// The planes through an edge of one polygon (points [first, first + count)) and a corner of the other
// that have the other polygon's every corner on the first one's side.
void Shaft::add_faces_through_edges(int first, int count, int other_first, int other_count) const {
  Vec3 centre(0.0);
  for (int i = 0; i < count; ++i) centre += points_[first + i] / double(count);
  for (int i = 0; i < count; ++i) {
    const Vec3& p = points_[first + i];
    const Vec3 edge = points_[first + (i + 1) % count] - p;
    for (int j = 0; j < other_count; ++j) {
      // Heights above the plane in units of |normal|, compared squared: most candidates are no face and
      // need no square root.
      Vec3 normal = glm::cross(edge, points_[other_first + j] - p);
      const double length_squared = glm::dot(normal, normal), slack_squared = tolerance_ * tolerance_ * length_squared;
      if (!(length_squared > 0)) continue;
      // The polygon lies on one side of any plane through its edge; one through its centre is its own plane.
      const double centre_height = glm::dot(normal, centre - p);
      if (centre_height * centre_height <= slack_squared) continue;
      if (centre_height > 0) normal = -normal;
      bool face = true;
      for (int k = 0; face && k < other_count; ++k) {
        const double height = glm::dot(normal, points_[other_first + k] - p);
        face = height <= 0 || height * height <= slack_squared;
      }
      if (face) add_plane(normal / std::sqrt(length_squared));
    }
  }
}

bool Shaft::outside(const Plane& plane, const std::array<Vec3, 4>& corners, int count) const {
  for (int i = 0; i < count; ++i)
    if (glm::dot(plane.normal, corners[i]) < plane.offset - tolerance_) return false;
  return true;
}

namespace {

// Whether segment x-y crosses the convex polygon (corners counter-clockwise about its normal) inside it.
bool crosses(const Vec3& x, const Vec3& y, const std::array<Vec3, 4>& corners, int count, const Vec3& normal) {
  const double hx = glm::dot(x - corners[0], normal), hy = glm::dot(y - corners[0], normal);
  if ((hx > 0) == (hy > 0) || hx == hy) return false;
  const Vec3 at = x + hx / (hx - hy) * (y - x);
  for (int i = 0; i < count; ++i)
    if (glm::dot(glm::cross(corners[(i + 1) % count] - corners[i], at - corners[i]), normal) <= 0) return false;
  return true;
}

}  // namespace

// Segments inside the hull, from each lifted polygon's centre to the other's centre and corners: one that
// crosses the polygon shows that it meets the hull, and no face need be found.
bool Shaft::crosses_probe(const std::array<Vec3, 4>& corners, int count, const Vec3& normal) const {
  if (crosses(a_centre_, b_centre_, corners, count, normal)) return true;
  for (int i = 0; i < a_count_; ++i)
    if (crosses(b_centre_, points_[i], corners, count, normal)) return true;
  for (int i = a_count_; i < point_count_; ++i)
    if (crosses(a_centre_, points_[i], corners, count, normal)) return true;
  return false;
}

Shaft::Look Shaft::look(const std::array<Vec3, 4>& corners, int count, const Vec3& normal) const {
  // The polygon's own plane with the hull wholly on one side: a wall the polygons stand beside, or the
  // patch either polygon lies on, unless the other reaches behind it (a leg through the floor).
  double hull_lo = HUGE_VAL, hull_hi = -HUGE_VAL, lo = HUGE_VAL, hi = -HUGE_VAL;
  for (int i = 0; i < point_count_; ++i) {
    const double d = glm::dot(normal, points_[i]);
    hull_lo = std::min(hull_lo, d);
    hull_hi = std::max(hull_hi, d);
  }
  for (int i = 0; i < count; ++i) {
    const double d = glm::dot(normal, corners[i]);
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  if (hull_lo >= hi - tolerance_ || hull_hi <= lo + tolerance_) return Look::outside;
  for (int axis = 0; axis < 3; ++axis) {
    bool above = true, below = true;
    for (int i = 0; i < count; ++i) {
      above = above && corners[i][axis] >= box_.hi[axis] - tolerance_;
      below = below && corners[i][axis] <= box_.lo[axis] + tolerance_;
    }
    if (above || below) return Look::outside;
  }
  for (int p = 0; p < plane_count_; ++p)
    if (outside(planes_[p], corners, count)) return Look::outside;
  return !faces_found_ && crosses_probe(corners, count, normal) ? Look::meets : Look::undecided;
}

void Shaft::find_faces() const {
  if (faces_found_) return;
  faces_found_ = true;
  add_faces_through_edges(0, a_count_, a_count_, point_count_ - a_count_);
  add_faces_through_edges(a_count_, point_count_ - a_count_, 0, a_count_);
}

bool Shaft::box_outside(const Box& b) const {
  for (int axis = 0; axis < 3; ++axis)
    if (b.lo[axis] >= box_.hi[axis] - tolerance_ || b.hi[axis] <= box_.lo[axis] + tolerance_) return true;
  for (int p = 0; p < plane_count_; ++p) {
    const Vec3& n = planes_[p].normal;
    const Vec3 lowest(n.x > 0 ? b.lo.x : b.hi.x, n.y > 0 ? b.lo.y : b.hi.y, n.z > 0 ? b.lo.z : b.hi.z);
    if (glm::dot(n, lowest) >= planes_[p].offset - tolerance_) return true;
  }
  return false;
}

namespace {
constexpr std::size_t kUndecidedBeforeFaces = 8;
// Nodes one search visits at most, about the cost of a link's rays: past them the shaft counts as holding
// patches, and the pairs under it search on from where it stopped.
constexpr int kMaxVisits = 64;
}  // namespace

ShaftSearch search_shaft(const Shaft& shaft, const ClusterTree& tree, const Scene& scene, const ShaftSearch* parent) {
  ShaftSearch result;
  if (tree.nodes().empty()) return result;
  // What blocks the parent's shaft most often blocks its children's: unless a plane rules it out, the
  // child's shaft counts as holding it, and the faces that could rule it out are not worth their cost.
  if (parent && parent->found >= 0 && shaft.look(scene.patches[parent->found]) != Shaft::Look::outside) return *parent;
  // Reused by the thread's searches: one a pair, millions a bake, each would allocate its own.
  thread_local std::vector<int> to_visit;
  if (parent)
    to_visit.assign(parent->nodes.rbegin(), parent->nodes.rend());
  else
    to_visit.assign(1, ClusterTree::kRoot);
  const auto patch_of = [&](int leaf) { return tree.patches()[tree.node(leaf).first]; };
  // Leaves a look leaves undecided wait for the faces, a few at a time: one that certainly meets the
  // shaft, found soon, spares the faces; a long search does not wait for its end.
  std::vector<int> undecided;
  const auto try_faces = [&] {
    if (undecided.empty()) return -1;
    shaft.find_faces();
    for (std::size_t i = 0; i < undecided.size(); ++i)
      if (shaft.look(scene.patches[patch_of(undecided[i])]) != Shaft::Look::outside) {
        const int leaf = undecided[i];
        undecided.erase(undecided.begin(), undecided.begin() + static_cast<std::ptrdiff_t>(i) + 1);
        return leaf;
      }
    undecided.clear();
    return -1;
  };
  // What is left to search: the leaf found in the shaft first, then the undecided, then the unvisited.
  const auto stop = [&](int found_leaf) {
    if (found_leaf >= 0) {
      result.nodes.push_back(found_leaf);
      result.found = patch_of(found_leaf);
    }
    result.nodes.insert(result.nodes.end(), undecided.begin(), undecided.end());
    result.nodes.insert(result.nodes.end(), to_visit.rbegin(), to_visit.rend());
    return result;
  };
  for (int visits = 0; !to_visit.empty(); ++visits) {
    if (visits == kMaxVisits) return stop(-1);
    const int index = to_visit.back();
    to_visit.pop_back();
    const ClusterNode& node = tree.node(index);
    if (shaft.box_outside(node.box)) continue;
    if (!node.is_leaf()) {
      to_visit.push_back(node.children[1]);
      to_visit.push_back(node.children[0]);
      continue;
    }
    const Shaft::Look look = shaft.look(scene.patches[patch_of(index)]);
    if (look == Shaft::Look::meets || (look == Shaft::Look::undecided && shaft.has_faces())) return stop(index);
    if (look == Shaft::Look::undecided) {
      undecided.push_back(index);
      if (undecided.size() >= kUndecidedBeforeFaces) {
        const int found = try_faces();
        if (found >= 0) return stop(found);
      }
    }
  }
  const int found = try_faces();
  return found >= 0 ? stop(found) : result;
}

}  // namespace penumbra

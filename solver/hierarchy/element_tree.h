// The hierarchy: each patch is the root of an element tree (quadtree for quads, 4-way midpoint split
// for triangles). Elements are split lazily and thread-safely during refinement; their geometry, and
// the key that seeds their samples, do not depend on which thread split them or when.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "solver/scene/scene.h"

namespace penumbra {

// A point of a triangle or quad from unit-square coordinates: bilinear on quads, folded barycentric
// on triangles, so stratified samples of the square stay stratified on the polygon.
Vec3 polygon_point(const std::array<Vec3, 4>& corners, int corner_count, double u, double v);

struct Element {
  int patch = 0;
  int depth = 0;
  std::uint64_t key = 0;           // stable identity: patch and path from the root
  int corner_count = 3;
  std::array<Vec3, 4> corners{};
  double area = 0;
  Element* parent = nullptr;
  std::array<std::unique_ptr<Element>, 4> children;

  int index = -1;                  // dense number, patch by patch in depth-first order, once refined

  bool is_leaf() const { return !children[0]; }
  Vec3 point(double u, double v) const { return polygon_point(corners, corner_count, u, v); }
  // Creates the four children once; safe to call from many threads. True for the one call that created
  // them, so that callers counting elements count each split once.
  bool split();

  // Upper bound of the penumbra weight over this element, computed once (refinement.cpp).
  std::once_flag weight_once;
  double weight_bound = 1;
  // Whether another surface cuts through this element's interior (a box standing on it, a leg through
  // it): visibility is discontinuous inside, where samples cannot see it. Computed once (refinement.cpp).
  std::once_flag crossed_once;
  bool crossed = false;
  // Leaves only: the share of the leaf's points that see the front of some surface (or nothing), so
  // that light can reach them and they can be seen: 0 under a box standing on it (refinement/uncovered.h).
  float uncovered = 1;

 private:
  std::once_flag split_once_;
};

class Hierarchy {
 public:
  // seed salts every element's key, and so every sample drawn from it (--seed).
  explicit Hierarchy(const Scene& scene, std::uint64_t seed = 0);
  const Scene& scene() const { return *scene_; }
  Element& root(int patch) { return *roots_[patch]; }
  const Element& root(int patch) const { return *roots_[patch]; }
  int patch_count() const { return static_cast<int>(roots_.size()); }
  std::size_t element_count() const;

 private:
  const Scene* scene_;
  std::vector<std::unique_ptr<Element>> roots_;
};

// Visits elements depth-first, parents before children, children in order.
template <class Visit>
void for_each_element(Element& e, Visit&& visit) {
  visit(e);
  if (!e.is_leaf())
    for (auto& c : e.children) for_each_element(*c, visit);
}
template <class Visit>
void for_each_element(const Element& e, Visit&& visit) {
  visit(e);
  if (!e.is_leaf())
    for (const auto& c : e.children) for_each_element(static_cast<const Element&>(*c), visit);
}

}  // namespace penumbra

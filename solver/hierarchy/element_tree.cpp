#include "solver/hierarchy/element_tree.h"

#include "solver/math/geometry.h"

namespace penumbra {
namespace {

std::unique_ptr<Element> make_child(const Element& parent, int index, std::array<Vec3, 4> corners) {
  auto child = std::make_unique<Element>();
  child->patch = parent.patch;
  child->depth = parent.depth + 1;
  // Keys only seed sampling: where great depth overflows them, a seed is merely reused.
  child->key = parent.key * 4 + static_cast<std::uint64_t>(index) + 1;
  child->corner_count = parent.corner_count;
  child->corners = corners;
  child->area = polygon_area(corners, parent.corner_count);
  child->parent = const_cast<Element*>(&parent);
  return child;
}

}  // namespace

Vec3 polygon_point(const std::array<Vec3, 4>& c, int corner_count, double u, double v) {
  if (corner_count == 4)
    return (1 - u) * (1 - v) * c[0] + u * (1 - v) * c[1] + u * v * c[2] + (1 - u) * v * c[3];
  if (u + v > 1) {
    u = 1 - u;
    v = 1 - v;
  }
  return c[0] + u * (c[1] - c[0]) + v * (c[2] - c[0]);
}

bool Element::split() {
  bool created = false;
  std::call_once(split_once_, [&] {
    created = true;
    const auto& c = corners;
    if (corner_count == 4) {
      const Vec3 m01 = 0.5 * (c[0] + c[1]), m12 = 0.5 * (c[1] + c[2]);
      const Vec3 m23 = 0.5 * (c[2] + c[3]), m30 = 0.5 * (c[3] + c[0]);
      const Vec3 centre = point(0.5, 0.5);
      children[0] = make_child(*this, 0, {c[0], m01, centre, m30});
      children[1] = make_child(*this, 1, {m01, c[1], m12, centre});
      children[2] = make_child(*this, 2, {centre, m12, c[2], m23});
      children[3] = make_child(*this, 3, {m30, centre, m23, c[3]});
    } else {
      const Vec3 m01 = 0.5 * (c[0] + c[1]), m12 = 0.5 * (c[1] + c[2]), m20 = 0.5 * (c[2] + c[0]);
      children[1] = make_child(*this, 1, {m01, c[1], m12, Vec3(0.0)});
      children[2] = make_child(*this, 2, {m20, m12, c[2], Vec3(0.0)});
      children[3] = make_child(*this, 3, {m01, m12, m20, Vec3(0.0)});
      children[0] = make_child(*this, 0, {c[0], m01, m20, Vec3(0.0)});
    }
  });
  return created;
}

Hierarchy::Hierarchy(const Scene& scene, std::uint64_t seed) : scene_(&scene) {
  roots_.reserve(scene.patches.size());
  for (std::size_t i = 0; i < scene.patches.size(); ++i) {
    const Patch& p = scene.patches[i];
    auto root = std::make_unique<Element>();
    root->patch = static_cast<int>(i);
    root->key = ((static_cast<std::uint64_t>(i) + 1) << 8) ^ (seed * 0x9E3779B97F4A7C15ull);
    root->corner_count = p.corner_count;
    root->corners = p.corners;
    root->area = p.area;
    roots_.push_back(std::move(root));
  }
}

std::size_t Hierarchy::element_count() const {
  std::size_t count = 0;
  for (const auto& r : roots_) for_each_element(static_cast<const Element&>(*r), [&](const Element&) { ++count; });
  return count;
}

}  // namespace penumbra

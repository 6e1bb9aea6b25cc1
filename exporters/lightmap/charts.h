// Charts of a generated atlas: connected near-coplanar faces laid flat in a plane of their own.
#pragma once

#include <vector>

#include "solver/scene/scene.h"

namespace penumbra::lightmaps {

struct Chart {
  std::vector<int> patches;
  Vec3 origin{0.0}, tangent{0.0}, bitangent{0.0};
  Vec2 min{0.0}, max{0.0};  // bounds of the projected corners, in scene units
  Vec2 project(const Vec3& p) const { return {glm::dot(p - origin, tangent), glm::dot(p - origin, bitangent)}; }
  Vec2 extent() const { return max - min; }
};

// Charts of one object's patches: faces grown across shared edges while their normals stay within
// 10 degrees of the first face's and their projection onto its plane covers nothing already in the
// chart; each turned in its plane to its smallest bounding rectangle, landscape.
std::vector<Chart> build_charts(const Scene& scene, const std::vector<int>& patches);

}  // namespace penumbra::lightmaps

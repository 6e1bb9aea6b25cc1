#include "solver/solution.h"

#include <fmt/format.h>

#include "solver/errors.h"
#include "solver/gather/final_gather.h"

namespace penumbra {

Rgb Solution::radiosity_at(int patch, const Vec3& point) const {
  return gather ? gather->at(patch, point) : penumbra::radiosity_at(mesh, patch, point);
}

std::uint64_t Solution::gather_rays() const { return gather ? gather->rays() : 0; }

VisibilityWork Solution::visibility_work() const { return gather ? gather->visibility_work() : stats.refine_visibility; }

Rgb Solution::object_mean_radiosity(int object, double* area) const {
  if (scene == nullptr) throw Error("object_mean_radiosity: the solution has no scene");
  Rgb weighted_radiosity{0.0};
  double total_area = 0.0;
  for (const Leaf& leaf : leaves) {
    if (leaf.patch < 0 || static_cast<std::size_t>(leaf.patch) >= scene->patches.size()) {
      throw Error(fmt::format("object_mean_radiosity: a leaf names patch {} of {}", leaf.patch,
                              scene->patches.size()));
    }
    if (scene->patches[leaf.patch].object != object) continue;
    weighted_radiosity += leaf.area * leaf.radiosity;
    total_area += leaf.area;
  }
  if (area != nullptr) *area = total_area;
  return total_area > 0 ? weighted_radiosity / total_area : Rgb(0.0);
}

}  // namespace penumbra

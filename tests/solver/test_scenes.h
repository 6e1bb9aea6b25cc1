// Shared by the solver tests: example scenes by name, and area-weighted means over objects.
#pragma once

#include <string>

#include "solver/errors.h"
#include "solver/pipeline.h"
#include "solver/scene/scene.h"

namespace penumbra::testing {

inline Scene load_example(const std::string& name) {
  return load_obj(std::string(PENUMBRA_SOURCE_DIR) + "/examples/" + name + "/" + name + ".obj");
}

inline int object_index(const Scene& scene, const std::string& name) {
  for (std::size_t i = 0; i < scene.objects.size(); ++i)
    if (scene.objects[i].name == name) return static_cast<int>(i);
  throw Error("no object " + name);
}

inline double mean_radiosity(const Solution& s, const std::string& object) {
  return s.object_mean_radiosity(object_index(*s.scene, object)).r;
}

inline SolverSettings settings_for(const std::string& oracle, double eps) {
  SolverSettings s;
  s.oracle = oracle;
  s.eps = eps;
  return s;
}

}  // namespace penumbra::testing

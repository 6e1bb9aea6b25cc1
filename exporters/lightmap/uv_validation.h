// Whether an object's own OBJ UVs can carry its lightmap.
#pragma once

#include <string>
#include <vector>

#include "solver/scene/scene.h"

namespace penumbra::lightmaps {

// Why the OBJ's own UVs of an object (its `patches`) cannot be used, or an empty string when they
// can: present on every face, in [0,1], not degenerate, no two faces overlapping. `absent` is set
// when no face has UVs at all (not worth a warning).
std::string uv_problem(const Scene& scene, const std::vector<int>& patches, bool* absent);

}  // namespace penumbra::lightmaps

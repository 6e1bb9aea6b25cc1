// The vector types every stage speaks in: double precision throughout, Embree's floats stay inside
// refinement/visibility.
#pragma once

#include <algorithm>

#include <glm/glm.hpp>

namespace penumbra {

using Vec3 = glm::dvec3;
using Vec2 = glm::dvec2;
using Rgb = glm::dvec3;  // linear RGB: reflectance, or radiosity (exitance, W/m^2 per channel)

inline double max_channel(const Rgb& c) { return std::max({c.r, c.g, c.b}); }

}  // namespace penumbra

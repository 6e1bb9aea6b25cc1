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

// The point as single-precision files (PLY, glTF) store it. Volatile: GCC 12 at -O3 vectorises the
// x and y round trips through float into a plain copy.
inline Vec3 single_precision(const Vec3& p) {
  const volatile float x = static_cast<float>(p.x), y = static_cast<float>(p.y), z = static_cast<float>(p.z);
  return Vec3(x, y, z);
}

}  // namespace penumbra

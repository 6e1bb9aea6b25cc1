// What the solve leaves for reconstruction: each leaf element with its constant radiosity.
#pragma once

#include <array>

#include "solver/math/vec.h"

namespace penumbra {

// One leaf element: a piece of a patch over which radiosity is constant in the solve.
struct Leaf {
  int patch = 0;
  int corner_count = 3;
  std::array<Vec3, 4> corners{};  // counter-clockwise seen from the front, like the patch
  double area = 0.0;
  Rgb radiosity{0.0};
};

}  // namespace penumbra

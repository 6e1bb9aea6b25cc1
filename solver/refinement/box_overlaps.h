// Which axis-aligned boxes overlap, found on a uniform grid instead of testing every pair: what the
// refiner uses to list the patches that may touch.
#pragma once

#include <utility>
#include <vector>

#include "solver/math/vec.h"

namespace penumbra {

struct Box {
  Vec3 lo{0.0}, hi{0.0};
};

// Whether two closed boxes overlap or touch.
inline bool boxes_overlap(const Box& a, const Box& b) {
  return a.lo.x <= b.hi.x && b.lo.x <= a.hi.x && a.lo.y <= b.hi.y && b.lo.y <= a.hi.y && a.lo.z <= b.hi.z &&
         b.lo.z <= a.hi.z;
}

// Every pair (p, q), p < q, of boxes that overlap or touch (closed boxes), sorted.
std::vector<std::pair<int, int>> overlapping_boxes(const std::vector<Box>& boxes);

}  // namespace penumbra

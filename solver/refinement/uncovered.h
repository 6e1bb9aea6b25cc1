// Which parts of each leaf other surfaces can see. A floor under a box standing on it, or a ceiling
// behind a lamp mounted flush, receives no light and shows none; averaged in with its lit neighbours it
// darkens every coarse element that holds it, as a source (its mean radiosity) and as a receiver (its
// links' form factors are means over its whole area). The solve weights both by each leaf's uncovered share.
#pragma once

#include <cstdint>

#include "solver/hierarchy/element_tree.h"
#include "solver/refinement/sampling.h"
#include "solver/refinement/visibility.h"

namespace penumbra {

// Whether one of `rays` cosine-distributed rays from x (on a surface with unit normal n) meets the
// front of a surface or leaves the scene; the directions are stratified draws from rng. Adds the
// rays cast to cast.
bool point_is_uncovered(const Vec3& x, const Vec3& n, const VisibilityOracle& visibility, int rays, SampleRng& rng,
                        std::uint64_t& cast);

// Sets Element::uncovered on every leaf: the share of a 3 x 3 grid of its points from which one of four
// cosine-distributed rays meets the front of a surface or leaves the scene. Deterministic per leaf.
// Returns the rays it cast.
std::uint64_t measure_uncovered(Hierarchy& hierarchy, const VisibilityOracle& visibility);

}  // namespace penumbra

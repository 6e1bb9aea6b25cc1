// The exact direct light on a planar receiver from polygonal emitters past polygonal occluders: the
// reference the solver's shadows are measured against (the seed's M3: light, occluder and receiver in
// distinct parallel planes, and anything else made of planar patches).
//
// E_direct(x) = sum over emitters of Ke * F_visible(x, emitter) and B(x) = Ke(x) + Kd(x) * E_direct(x).
// F_visible(x, S) = F(x, S) - F(x, occluded part of S). The occluded part of S is the union of the
// central projections from x onto S's plane of the occluders (each first cut to the cone from x over S
// and to the slab between x and S's plane, where alone it can block a segment from x to S); the union
// is measured by inclusion-exclusion over the projections' intersections, all convex. Form factors
// add over area, so the result is exact to rounding.
//
// This is the radiosity itself when every non-receiver surface has Kd = 0 (the seed's M3 convention:
// nothing but the emitters sends light to the receiver); otherwise it is the exact direct component
// only, and ExactDirectSetup::exact_radiosity says so.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "solver/scene/scene.h"

namespace penumbra {

struct ExactEmitter {
  std::vector<Vec3> polygon;  // convex, counter-clockwise about normal
  Vec3 normal{0.0};           // one-sided: only points in front of it are lit
  Rgb emission{0.0};          // Ke, emitted radiosity
  int patch = -1;             // the scene patch it came from, -1 when built by hand
};

struct ExactDirectSetup {
  int receiver_object = -1;
  std::vector<int> receiver_patches;          // all in one plane, facing receiver_normal
  Vec3 receiver_normal{0.0};
  std::vector<ExactEmitter> emitters;
  // Convex polygons that block light from both sides. An emitter's own polygon is listed here
  // too (it may shadow another emitter) and is skipped when the light comes from that emitter.
  std::vector<std::vector<Vec3>> occluders;
  std::vector<int> occluder_emitter;          // per occluder: index into emitters, or -1
  bool exact_radiosity = false;               // every non-receiver surface has Kd = 0
};

// Decides whether the scene's direct light on receiver_object can be computed exactly, and collects
// what that needs. Every patch of another object is an occluder (both sides); those with Ke > 0 are
// emitters as well. Returns nullopt, with the reason in *reason when given, if receiver_object does
// not exist, has no patches, its patches are not in one plane facing one way, or no other patch emits.
std::optional<ExactDirectSetup> exact_direct_setup(const Scene& scene, int receiver_object,
                                                   std::string* reason = nullptr);

// Form factor from point x (unit normal n) to the part of the convex polygon source that no occluder
// hides. Throws Error when an occluder that could block passes through x (the projection from x is
// then unbounded) or when inclusion-exclusion would need more than 2^20 intersections.
double visible_form_factor(const Vec3& x, const Vec3& n, const std::vector<Vec3>& source,
                           const std::vector<std::vector<Vec3>>& occluders);

struct ExactDirectLight {
  Rgb irradiance{0.0};             // E_direct(x)
  // Per emitter, the fraction of its form factor that the occluders leave: 1 fully lit, 0 umbra;
  // 1 as well where the emitter is wholly behind x or x is behind it (no shadow to speak of).
  std::vector<double> visibility;

  // The per-emitter visibility V with the largest V(1 - V): the seed's weight W = T V(1 - V) + 1
  // takes the maximum over sources, so this is the V the penumbra weight and penumbra masks use.
  double most_penumbral_visibility() const;
};

// Direct irradiance and per-emitter visibility at a receiver point with unit normal n.
ExactDirectLight exact_direct_light(const ExactDirectSetup& setup, const Vec3& x, const Vec3& n);

// B(x) = emission + kd * E_direct(x); kd and emission are the receiver's material at x.
Rgb exact_direct_radiosity(const ExactDirectSetup& setup, const Vec3& x, const Vec3& n, const Rgb& kd,
                           const Rgb& emission = Rgb(0.0));

}  // namespace penumbra

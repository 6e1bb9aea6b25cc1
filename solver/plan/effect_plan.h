// What light transport this scene calls for, decided once from the scene before any work: rays only
// where something can occlude, the penumbra weight only where a penumbra can fall, one channel for a
// grey scene, links only between surfaces that can pass light on. Each decision is said in a line.
#pragma once

#include <string>
#include <vector>

#include "solver/scene/scene.h"

namespace penumbra {

struct EffectPlan {
  bool trace_visibility = true;   // false: every surface faces into one convex hull, v(x,y) = 1
  bool weight_penumbrae = true;   // false: W = 1 (no occlusion, or an unweighted oracle)
  int channels = 3;               // 1: every Kd and Ke is grey, solved once and copied to RGB
  // true: the surfaces close on themselves (every edge joins exactly two faces, oppositely wound),
  // so every point sees surfaces over its whole hemisphere and its form factors sum to exactly 1;
  // the solve then rescales each leaf's to 1, conserving energy where reflectance nears one.
  // Otherwise each leaf's sum is capped only where the solve needs it to contract (radiosity_solve.cpp).
  bool closed_environment = false;
  std::vector<std::string> notes; // one line per decision, for stderr and stats.json

  // Light can pass from source patch s to receiver patch r and on: r reflects, and s emits or reflects.
  static bool light_passes_on(const Scene& scene, int receiver, int source);
};

EffectPlan plan_effects(const Scene& scene, bool oracle_is_weighted);

}  // namespace penumbra

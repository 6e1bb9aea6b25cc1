// The solve: gather over links, then push-pull through each element tree (Hanrahan et al. 1991),
// Gauss-Seidel patch by patch, until the bound on the remaining error is below the tolerance.
#pragma once

#include <vector>

#include "solver/plan/effect_plan.h"
#include "solver/hierarchy/element_tree.h"
#include "solver/progress.h"
#include "solver/refinement/refinement.h"
#include "solver/settings.h"
#include "solver/solve/cluster_transfer.h"

namespace penumbra {

struct SolveResult {
  std::vector<Rgb> radiosity;   // per element, by Element::index (inner elements: mean over the uncovered part)
  std::vector<double> leaf_scale;  // per leaf, by Element::index: the correction of its form-factor sum
  // Per element: its area over its uncovered part's (Element::uncovered), by which light it receives is
  // concentrated on its uncovered part; 0 where nothing is uncovered.
  std::vector<double> spread;
  int iterations = 0;
  // Stopping rule (shared/reference-data.md): |B - B*| <= |dB| g / (1 - g) for a contraction of factor
  // g, the largest reflectance x form-factor sum over the leaves; this bound relative to max B is what `tol` limits.
  double residual = 0;
  bool converged = false;
  std::vector<Rgb> cluster_irradiance;  // per element: what its cluster links bring (before reflectance)
};

// Numbers every element (Element::index) patch by patch in depth-first order; returns the count.
std::size_t index_elements(Hierarchy& hierarchy);

// The cluster tree and the links through it; none where tree is null.
struct ClusterLinks {
  const ClusterTree* tree = nullptr;
  const std::vector<ClusterLink>* links = nullptr;
};

SolveResult solve_radiosity(Hierarchy& hierarchy, const std::vector<Link>& links, const EffectPlan& plan,
                            const SolverSettings& settings, ProgressObserver* progress, ClusterLinks clusters = {});

}  // namespace penumbra

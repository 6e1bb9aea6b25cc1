// What the solver hands on: the leaves of every element tree with their radiosity, a conforming
// (crack-free) triangulation of them with smooth vertex radiosity, and the run's statistics.
// Exporters read this and nothing else of the solver.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "solver/reconstruction/leaf.h"
#include "solver/reconstruction/reconstruction.h"
#include "solver/refinement/visibility.h"
#include "solver/scene/scene.h"

namespace penumbra {

class FinalGather;

struct PhaseSeconds {
  // write: the outputs, texels and probes gathered as they are written (the solve gathers only vertices).
  double load = 0, plan = 0, refine = 0, solve = 0, gather = 0, write = 0, total = 0;
};

struct SolveStats {
  std::string oracle;
  double eps = 0, T = 0;
  int samples = 0;
  std::string lower_bound;
  std::size_t patches = 0, elements = 0, leaves = 0, links = 0;
  std::uint64_t rays = 0;
  // Inside the visibility oracle when refinement ended: every attempt's rays (a coarsened bake's discarded ones too).
  VisibilityWork refine_visibility;
  std::size_t gathered_links = 0;  // link directions the final gather evaluates at each point
  std::size_t cluster_links = 0;   // links through clusters (--clusters), beside the element links
  // Per element link, what visibility it needs: rays (its shaft was not found empty), or none (v = 1
  // exactly). Cluster links are not culled: they trace their rays wherever visibility is traced.
  std::size_t links_traced = 0, links_unoccluded = 0;
  // The penumbra weight: elements that cast its rays, the emitters they cast them toward, and the
  // patches found in those emitters' shafts (0 where shaft culling is off).
  std::size_t weight_elements_traced = 0, weight_emitters_traced = 0, weight_occluders = 0;
  // Patches part of which sees only the inside of a solid (Element::uncovered: a floor under a box),
  // and the area of those parts, in scene units squared; beside the scene's whole surface.
  std::size_t covered_patches = 0;
  double covered_area = 0, surface_area = 0;
  int iterations = 0;
  double residual = 0;          // bound on the relative error left by stopping: |dB|*rho/(1-rho)/|B|
  PhaseSeconds seconds;
  double peak_memory_mib = 0;   // the process's peak resident memory (ru_maxrss) when the stats were taken
  std::vector<std::string> warnings;
};

struct Solution {
  const Scene* scene = nullptr;
  std::vector<Leaf> leaves;                       // grouped by patch, in patch order
  std::vector<std::size_t> patch_leaf_begin;      // leaves of patch p: [begin[p], begin[p+1])
  ConformingMesh mesh;                            // built from the leaves; vertex values gathered when `gather` is set
  std::shared_ptr<const FinalGather> gather;      // Reconstruction::gather: evaluates every output point
  SolveStats stats;

  // Radiosity at a point of a patch, as every output reads it (texels, vertices, probes, the study's grid).
  Rgb radiosity_at(int patch, const Vec3& point) const;

  // Shadow rays the final gather has cast so far (it runs whenever an output reads a point).
  std::uint64_t gather_rays() const;

  // Inside the visibility oracle so far: refinement's work and the final gather's.
  VisibilityWork visibility_work() const;

  // Area-weighted mean radiosity of one object's leaves, and its area.
  Rgb object_mean_radiosity(int object, double* area = nullptr) const;
};

}  // namespace penumbra

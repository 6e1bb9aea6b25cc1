// Every knob of the solver, with its default and meaning in one place; the command line
// (plugin/bake_command.cpp) exposes each under the same name and README.md lists them.
#pragma once

#include <cstddef>
#include <string>

namespace penumbra {

// The form factor a link carries into the solve.
enum class Transport {
  mean,      // the samples' mean <k> Aj (unbiased; the oracles keep their bounds and decisions)
  midpoint,  // TEB's middle value (k_max + k_min)/2 Aj for teb and tebw, as in the seed's tables
};

// How values at output points (texels, vertices, probes) are made from the solved hierarchy.
enum class Reconstruction {
  gather,  // final gather: links whose light may vary over their receiver are evaluated at the point
  smooth,  // linear interpolation of the leaves' constant radiosity over the conforming mesh
};

enum class LowerBound {
  sampled,  // k_min is the smallest sampled kernel value: bound and TEB's middle value use it
  zero,     // the seed's M3/M4 runs: k_min = 0 in the bound and in TEB's middle value (F~ = k_max A / 2)
};

struct SolverSettings {
  std::string oracle = "tebw";        // ceb | teb | cebw | tebw | bf (refinement_oracle.h)
  double eps = 0.01;                  // Feps: a link is accepted when the oracle's bound is <= eps
  double T = 45;                      // weight of the penumbra in W(x) = T Vx (1 - Vx) + 1
  int samples = 16;                   // kernel sample pairs per link (stratified, fixed seed)
  double min_area = 0;                // elements this small are not split; 0 = 1e-5 x total area
  LowerBound lower_bound = LowerBound::sampled;
  double tol = 1e-4;                  // stop when the bound on the remaining error, relative to max B, is below
  int threads = 0;                    // 0 = all cores; results are the same bits for every count
  int max_iterations = 200000;        // sweeps at most; reaching it is a warning, not an error
  std::size_t max_links = 0;          // 0 = no limit; else refinement coarsens (eps doubled) to fit
  std::size_t memory_budget_mb = 0;   // 0 = no limit; likewise for the hierarchy's estimated memory
  Transport transport = Transport::mean;
  Reconstruction reconstruction = Reconstruction::gather;
  double gather_eps = 0.002;          // gather a link where its light may vary over the receiver by more than this x max B
  int gather_rays = 16;               // shadow rays per gathered link and point (more where they disagree)
};

}  // namespace penumbra

// `penumbra bench-rays SCENE.obj [--rays N] [--threads T] [--coherent|--random] [--depth D] [--json]`: occlusion
// throughput on the scene's own Embree BVH, as the bake builds it, through VisibilityOracle::visible()
// (what the bake calls) and through plain rtcOccluded16 and rtcOccluded1 loops on the same segments;
// rays per second per thread of each, and whether their answers agree on every segment.
#pragma once

#include <cstddef>
#include <string>

#include <CLI/CLI.hpp>

#include "plugin/solver_options.h"

namespace penumbra {

struct BenchRaysOptions {
  std::string scene;
  std::size_t rays = 4'000'000;  // segments traced by each of the three paths
  SolverOptions solver;          // --threads, as bake takes it
  bool coherent = false;         // --coherent, the default: the 16 segments of a packet share a pair of patches or elements
  bool random = false;           // --random: every segment its own patch pair
  int depth = 0;                 // coherent packets join cells of side 2^-depth of their patches
  bool json = false;             // one JSON line on stdout instead of the table
};

void setup_bench_rays(CLI::App& app, BenchRaysOptions& options);
// Returns the process exit code; throws penumbra errors for main to report.
int run_bench_rays(const BenchRaysOptions& options);

}  // namespace penumbra

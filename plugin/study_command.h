// `penumbra study SCENE.obj -o DIR`: what accuracy costs in time. Every combination of oracle, Feps
// and T is baked as its own process and timed; its radiosity on an N x N grid over the receiver is
// measured against a reference (exact, converged or a file), beside Cycles at given sample counts.
// Writes DIR/study.csv, DIR/report.md and the plots (study/plot_study.py).
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace penumbra {

struct StudyOptions {
  std::string scene;
  std::string outdir;
  std::vector<std::string> oracles{"ceb", "teb", "cebw", "tebw", "bf"};
  std::vector<double> eps{0.02, 0.015, 0.01, 0.007, 0.005};
  std::vector<double> T{25, 35, 45};        // weighted oracles run once per T
  std::string receiver = "floor";           // the planar object the error is measured on
  int grid = 64;                            // N: cells per side of the grid
  std::string reference = "auto";           // auto (exact where it exists, else converged) | exact | converged | FILE.csv
  double converged_eps = 1e-5;              // the seed's reference: CEB at this Feps
  std::string lower_bound = "sampled";
  int samples = 16;
  int threads = 0;
  std::vector<int> cycles;                  // Cycles sample counts; empty = no Cycles runs
  std::string blender = "blender";
  std::string cache;                        // converged references; default $XDG_CACHE_HOME/penumbra or ~/.cache/penumbra
  std::string progress = "auto";
};

void setup_study(CLI::App& app, StudyOptions& options);
int run_study(const StudyOptions& options);

}  // namespace penumbra

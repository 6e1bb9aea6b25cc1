// What a study writes about its runs: study.csv (one row per run) and report.md (the table of runs
// and the comparison at equal error).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "solver/scene/scene.h"
#include "study/error_metrics.h"
#include "study/receiver_grid.h"

namespace penumbra {

// One timed bake of the study: Penumbra at an oracle, Feps and T, or Cycles at a sample count.
struct StudyRun {
  static StudyRun penumbra(std::string oracle, double eps, double T);
  static StudyRun cycles(int samples);

  std::string method;  // "penumbra" or "cycles"
  std::string oracle;
  double eps = 0, T = 0;
  int samples = 0;
  std::size_t links = 0;
  std::uint64_t rays = 0;
  double load = 0, refine = 0, solve = 0, total = 0, process = 0;  // seconds; process: the bake as its own process
  GridErrors errors;
  std::string grid_file;  // its grid, relative to the study's folder

  std::string label() const;       // "tebw T=45 Feps=0.01", "ceb Feps=0.01", "Cycles 64 spp"
  std::string curve_name() const;  // the runs one error-against-time curve joins: "tebw T=45", "ceb", "Cycles"
};

// Seconds a curve needs to reach a target RMS: in order of process seconds, interpolated log-log
// between the last run above the target and the first at or below it; that run's seconds when it is
// the fastest; < 0 when no run reaches the target.
double seconds_to_reach(std::vector<const StudyRun*> curve, double target);

void write_study_csv(const std::vector<StudyRun>& runs, const std::filesystem::path& file);

// What report.md says besides the runs.
struct StudyContext {
  std::string scene_path;
  const Scene* scene = nullptr;
  const ReceiverGrid* grid = nullptr;
  std::string reference;         // how the reference was made
  std::size_t penumbra_cells = 0;
  std::string machine;           // CPU model and cores
  std::string bake_settings;     // the options every bake shared, as passed
};

void write_report(const StudyContext& context, const std::vector<StudyRun>& runs, const std::filesystem::path& file);

// "<CPU model>, <n> cores", as the report states where it was timed.
std::string machine_description();

}  // namespace penumbra

// `penumbra study SCENE.obj -o DIR`: the command line of the study (study/study.h), which writes
// DIR/study.csv, DIR/report.md and the plots.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "plugin/solver_options.h"
#include "study/study.h"

namespace penumbra {

struct StudyOptions {
  StudySettings study;
  SolverOptions bake;  // --samples, --lower-bound and --threads, as bake takes them
  std::string outdir;
  std::string progress = "auto";
};

void setup_study(CLI::App& app, StudyOptions& options);
// Returns the process exit code; throws penumbra errors for main to report.
int run_study(const StudyOptions& options);

}  // namespace penumbra

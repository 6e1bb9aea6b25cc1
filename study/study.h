// `penumbra study`: what accuracy costs in time. Every combination of oracle, Feps and T is baked as
// its own process and timed; its radiosity on an N x N grid over the receiver is measured against a
// reference (exact, converged or a file), beside Cycles at given sample counts. Writes study.csv,
// report.md and the plots (plot_study.py). The options' meanings are `penumbra study --help`'s.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "solver/progress.h"
#include "solver/scene/scene.h"
#include "solver/settings.h"
#include "study/receiver_grid.h"

namespace penumbra {

// The bake settings a study passes to every run (and its converged reference) alike: transport,
// reconstruction and weighted-links let the seed's tables be re-run with the seed's midpoint, without
// the gather and with every link weighted.
inline const std::vector<std::string> kSharedBakeSettings{"samples", "lower-bound", "transport", "reconstruction", "weighted-links", "threads"};

struct StudySettings {
  std::string scene;
  std::vector<std::string> oracles{"ceb", "teb", "cebw", "tebw", "bf"};
  std::vector<double> eps{0.02, 0.015, 0.01, 0.007, 0.005};
  std::vector<double> T{25, 35, 45};  // the weighted oracles run once per T, the others at 45
  std::string receiver = "floor";
  int grid = 64;
  std::string reference = "auto";     // auto | exact | converged | a CSV file
  double converged_eps = 1e-5;
  SolverSettings bake;                // kSharedBakeSettings go to every bake; oracle, eps and T are the study's
  std::vector<int> cycles;            // empty: no Cycles runs
  std::string blender = "blender";
  std::string cache;                  // empty: cache_directory's default (study/reference_cache.h)
};

// The programs a study runs besides Blender.
struct StudyTools {
  std::filesystem::path penumbra;  // bakes every run; its bytes key the converged reference's cache
  std::filesystem::path scripts;   // the folder holding cycles_bake.py and plot_study.py
};

// Progress of a study: the solver's observer, and notes the user should read (where a slow reference is cached).
class StudyObserver : public ProgressObserver {
 public:
  virtual void note(const std::string& message) = 0;
};

class Study {
 public:
  // Checks the settings (OptionError) and that the scripts are there (Error), loads the scene and
  // lays the grid over its receiver.
  Study(StudySettings settings, StudyTools tools);
  // Bakes every run and writes every result into dir; throws Interrupted once progress is cancelled.
  void run(const std::filesystem::path& dir, StudyObserver& progress) const;

 private:
  StudySettings settings_;
  StudyTools tools_;
  Scene scene_;
  ReceiverGrid grid_;
};

}  // namespace penumbra

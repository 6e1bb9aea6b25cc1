#include "plugin/study_command.h"

#include <chrono>
#include <filesystem>
#include <system_error>

#include "plugin/data_directory.h"
#include "plugin/output_stage.h"
#include "plugin/progress_display.h"

namespace penumbra {
namespace fs = std::filesystem;
namespace {

class StudyDisplay : public StudyObserver {
 public:
  explicit StudyDisplay(ProgressDisplay& display) : display_(display) {}
  void update(const std::string& phase, double done, double total) override { display_.update(phase, done, total); }
  void warn(const std::string& message) override { display_.warn(message); }
  bool cancelled() const override { return display_.cancelled(); }
  void note(const std::string& message) override { display_.note(message); }

 private:
  ProgressDisplay& display_;
};

}  // namespace

void setup_study(CLI::App& app, StudyOptions& o) {
  StudySettings& s = o.study;
  CLI::App* study = app.add_subcommand("study", "Measure error against time for every oracle, Feps and T, beside Cycles");
  study->add_option("scene", s.scene, "OBJ scene")->required()->check(CLI::ExistingFile);
  study->add_option("-o,--output", o.outdir, "Output directory: study.csv, report.md, plots")->required();
  study->add_option("--oracles", s.oracles, "oracles to run")->delimiter(',')->capture_default_str();
  study->add_option("--eps", s.eps, "Feps values")->delimiter(',')->capture_default_str();
  study->add_option("--T", s.T, "T values of the weighted oracles")->delimiter(',')->capture_default_str();
  study->add_option("--receiver", s.receiver, "the planar object the error is measured on")->capture_default_str();
  study->add_option("--grid", s.grid, "cells per side of the measuring grid (2..1024)")->capture_default_str();
  study->add_option("--reference", s.reference,
                    "auto (exact where it exists, else converged), exact (Lambert's formula over the unoccluded part of "
                    "each emitter, where nothing but the receiver reflects), converged (CEB at --converged-eps, cached) "
                    "or a CSV i,j,r,g,b")
      ->capture_default_str();
  study->add_option("--converged-eps", s.converged_eps, "Feps of the converged CEB reference")->capture_default_str();
  o.bake.add_to(*study, kSharedBakeSettings);
  study->add_option("--cycles", s.cycles,
                    "Cycles sample counts to bake beside (needs Blender; DIFFUSE bake, adaptive sampling and denoising off)")
      ->delimiter(',');
  study->add_option("--blender", s.blender, "the Blender executable")->capture_default_str();
  study->add_option("--cache", s.cache,
                    "where converged references are kept: $XDG_CACHE_HOME/penumbra, else ~/.cache/penumbra");
  add_progress_option(*study, o.progress);
}

int run_study(const StudyOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  ProgressDisplay display(parse_progress_style(o.progress));
  StudySettings settings = o.study;
  settings.bake = o.bake.settings();
  const fs::path executable = own_executable();
  const Study study(settings, StudyTools{executable, data_directory(executable, "study")});
  OutputStage stage(o.outdir);
  StudyDisplay progress(display);
  study.run(stage.dir(), progress);
  stage.commit();
  display.done(o.outdir, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return 0;
}

}  // namespace penumbra

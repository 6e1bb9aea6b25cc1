// The progress protocol on stderr. Three forms of the same events:
//   bar   (a terminal): one line redrawn in place, "refine [#####.....] 48%  ETA 3s";
//   plain (a pipe or file): a line per phase and per tenth of it;
//   json  (--progress json, read by the Blender add-on): one JSON object per line, each with "event":
//     {"event":"phase","phase":"refine"}
//     {"event":"progress","phase":"refine","done":120,"total":250,"fraction":0.48,"elapsed":1.2,"eta":1.3}
//     {"event":"note","message":"visibility: not traced (...)"}
//     {"event":"warning","message":"..."}
//     {"event":"done","outdir":"out","seconds":2.5}
//     {"event":"error","message":"scene.obj:12: ...","exit_code":3}
//   none  (--progress none): nothing but warnings; errors are reported as ever.
// Ctrl-C sets the cancelled flag; the solver then stops at its next check and nothing is written.
#pragma once

#include <chrono>
#include <mutex>
#include <string>

#include <CLI/CLI.hpp>

#include "solver/progress.h"

namespace penumbra {

enum class ProgressStyle { bar, plain, json, none };

// "auto" picks bar on a terminal and plain otherwise.
ProgressStyle parse_progress_style(const std::string& name);

// --progress, as bake, study and batch take it.
void add_progress_option(CLI::App& command, std::string& style);

class ProgressDisplay : public ProgressObserver {
 public:
  explicit ProgressDisplay(ProgressStyle style);
  ~ProgressDisplay() override;
  void update(const std::string& phase, double done, double total) override;
  void warn(const std::string& message) override;
  bool cancelled() const override;
  void note(const std::string& message);
  void done(const std::string& outdir, double seconds);

 private:
  void end_bar_line();

  ProgressStyle style_;
  std::mutex mutex_;
  std::string phase_;
  std::chrono::steady_clock::time_point phase_start_, last_draw_;
  int last_tenth_ = -1;
  bool bar_drawn_ = false;
};

// Installs the SIGINT/SIGTERM handler behind ProgressDisplay::cancelled().
void install_interrupt_handler();
bool interrupt_requested();

}  // namespace penumbra

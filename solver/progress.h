// How long work reports itself. The solver calls a ProgressObserver from any thread; the command line
// turns it into a terminal bar, plain lines or JSON lines (plugin/progress_display.h).
#pragma once

#include <string>

namespace penumbra {

class ProgressObserver {
 public:
  virtual ~ProgressObserver() = default;
  // Phase `phase` has done `done` of `total` units (total 0: unknown). Thread-safe, cheap to call often.
  virtual void update(const std::string& phase, double done, double total) = 0;
  // A warning the user should see (also collected in the run's statistics).
  virtual void warn(const std::string& message) = 0;
  // True once the user asked to stop (Ctrl-C); the solver then throws Interrupted.
  virtual bool cancelled() const { return false; }
};

}  // namespace penumbra

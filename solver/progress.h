// How long work reports itself. The solver calls a ProgressObserver from any thread; the command line
// turns it into a terminal bar, plain lines or JSON lines (plugin/progress_display.h).
#pragma once

#include <cstddef>
#include <mutex>
#include <string>
#include <utility>

#include "solver/errors.h"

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

// One phase's units, finished by any threads in any order, reported as they finish (no observer: silent).
class PhaseCounter {
 public:
  PhaseCounter(ProgressObserver* observer, std::string phase, std::size_t total)
      : observer_(observer), phase_(std::move(phase)), total_(total) {
    if (observer_) observer_->update(phase_, 0, static_cast<double>(total_));
  }
  // Counts `units` more as finished; throws Interrupted once the user asked to stop.
  void add(std::size_t units) {
    if (!observer_) return;
    if (observer_->cancelled()) throw Interrupted();
    // Counted and reported under one lock, so that the reports never go backwards.
    std::lock_guard<std::mutex> lock(mutex_);
    done_ += units;
    observer_->update(phase_, static_cast<double>(done_), static_cast<double>(total_));
  }

 private:
  ProgressObserver* observer_;
  std::string phase_;
  std::size_t total_;
  std::mutex mutex_;
  std::size_t done_ = 0;
};

}  // namespace penumbra

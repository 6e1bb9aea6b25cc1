// Typed errors of the solver library. Library code throws these with context; only the command line
// (plugin/main.cpp) and the Blender add-on's operators turn them into messages and exit codes.
#pragma once

#include <stdexcept>
#include <string>

namespace penumbra {

// Base of every error Penumbra throws on purpose.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A scene file (OBJ or MTL) is unreadable or malformed; names the file and, where it applies, the line.
class InputError : public Error {
 public:
  InputError(std::string file, int line, const std::string& message)
      : Error(line > 0 ? file + ":" + std::to_string(line) + ": " + message : file + ": " + message),
        file_(std::move(file)),
        line_(line) {}
  const std::string& file() const { return file_; }
  int line() const { return line_; }

 private:
  std::string file_;
  int line_;
};

// The scene loads but there is nothing to compute: no emitter, or no surface with area.
class NothingToBake : public InputError {
 public:
  using InputError::InputError;
};

// An option value is out of its documented range.
class OptionError : public Error {
 public:
  using Error::Error;
};

// An output could not be written; the previous output directory is left as it was.
class OutputError : public Error {
 public:
  using Error::Error;
};

// The user interrupted the run (Ctrl-C); the message says what was kept (for a bake, nothing).
class Interrupted : public Error {
 public:
  explicit Interrupted(const std::string& what = "interrupted: nothing was written") : Error(what) {}
};

// Even unsubdivided, the scene's estimated memory exceeds the memory budget (--memory-budget):
// baking it would meet the kernel's OOM killer, so it stops first.
class MemoryBudgetError : public Error {
 public:
  using Error::Error;
};

// A numerical invariant failed (a NaN or Inf would have left the solver): a bug, never bad input.
class NumericalError : public Error {
 public:
  using Error::Error;
};

}  // namespace penumbra

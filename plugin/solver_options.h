// The solver's settings on a command line: one option per row of solver_setting_table(), with the
// row's meaning and the default settings' value. Values are read as text and parsed once the
// command line is, so a bad one is an OptionError (exit 2) naming what the option takes, reported
// like any other error (a JSON event with --progress json).
#pragma once

#include <map>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "solver/settings.h"

namespace penumbra {

class SolverOptions {
 public:
  SolverOptions() = default;
  SolverOptions(const SolverOptions&) = delete;  // the command line holds references into text_
  SolverOptions& operator=(const SolverOptions&) = delete;

  // Registers the named rows, or every row when names is empty.
  void add_to(CLI::App& command, const std::vector<std::string>& names = {});
  // The default settings with each registered option's value; throws OptionError.
  SolverSettings settings() const;

 private:
  void add_row(CLI::App& command, const SolverSettingRow& row);

  std::map<std::string, std::string> text_;  // by option name; the default's text until given
};

}  // namespace penumbra

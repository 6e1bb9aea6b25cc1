// Runs another program (a bake of one study run, Blender, the plot script) and waits for it.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace penumbra {

struct ProcessResult {
  int exit_code = -1;     // the program's exit status; 128 + signal when a signal ended it
  double seconds = 0;     // wall time from start to exit
};

// argv[0] is looked up on PATH. stdout and stderr go to log (appended). Throws Error if it cannot start.
ProcessResult run_process(const std::vector<std::string>& argv, const std::filesystem::path& log);

// The last line of a log, for one-line error messages.
std::string last_line(const std::filesystem::path& log);

}  // namespace penumbra

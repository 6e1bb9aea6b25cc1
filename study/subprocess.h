// Runs another program (a bake of one study run or of one batch scene, Blender, the plot script)
// and waits for it, or follows it while others run.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace penumbra {

struct ProcessResult {
  int exit_code = -1;     // the program's exit status; 128 + signal when a signal ended it
  double seconds = 0;     // wall time from start to exit
};

// A started program whose stdout and stderr go to a log (appended), stdin from /dev/null. With
// own_group it runs in a process group of its own, so that it and its children are stopped together
// (interrupt) and a Ctrl-C at the terminal reaches only the parent, which decides what to stop;
// without, the Ctrl-C reaches it directly.
class ChildProcess {
 public:
  // argv[0] is looked up on PATH. Throws Error if it cannot start.
  ChildProcess(const std::vector<std::string>& argv, const std::filesystem::path& log, bool own_group);
  ~ChildProcess();  // kills and reaps a child still running
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  // The result once the program has ended, without blocking.
  std::optional<ProcessResult> poll();
  ProcessResult wait();
  // Sends SIGINT (penumbra then stops and writes nothing), or SIGKILL when forced, to the program and,
  // with own_group, to its children.
  void interrupt(bool force = false);

 private:
  ProcessResult finished(int status);

  pid_t pid_ = 0;
  bool own_group_;
  std::chrono::steady_clock::time_point start_;
  std::optional<ProcessResult> result_;
};

// Starts the program in the caller's process group and waits for it (see ChildProcess).
ProcessResult run_process(const std::vector<std::string>& argv, const std::filesystem::path& log);

// The last line of a log, for one-line error messages.
std::string last_line(const std::filesystem::path& log);

}  // namespace penumbra

#include "study/subprocess.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include "solver/errors.h"

extern char** environ;

namespace penumbra {

ChildProcess::ChildProcess(const std::vector<std::string>& argv, const std::filesystem::path& log, bool own_group)
    : own_group_(own_group) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  if (own_group) {
    posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETPGROUP);
    posix_spawnattr_setpgroup(&attributes, 0);
  }
  start_ = std::chrono::steady_clock::now();
  const int error = posix_spawnp(&pid_, args[0], &actions, &attributes, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attributes);
  if (error != 0) throw Error("cannot run " + argv[0] + ": " + std::strerror(error));
}

ChildProcess::~ChildProcess() {
  if (result_) return;
  interrupt(true);
  wait();
}

ProcessResult ChildProcess::finished(int status) {
  ProcessResult result;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  result_ = result;
  return result;
}

std::optional<ProcessResult> ChildProcess::poll() {
  if (result_) return result_;
  int status = 0;
  if (waitpid(pid_, &status, WNOHANG) == pid_) return finished(status);
  return std::nullopt;
}

ProcessResult ChildProcess::wait() {
  if (result_) return *result_;
  int status = 0;
  while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
  }
  return finished(status);
}

void ChildProcess::interrupt(bool force) {
  if (!result_) kill(own_group_ ? -pid_ : pid_, force ? SIGKILL : SIGINT);
}

ProcessResult run_process(const std::vector<std::string>& argv, const std::filesystem::path& log) {
  return ChildProcess(argv, log, false).wait();
}

std::string last_line(const std::filesystem::path& log) {
  std::ifstream in(log);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

}  // namespace penumbra

#include "solver/memory/memory.h"

#include <sys/resource.h>

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <limits>
#include <string>

namespace penumbra {
namespace {

constexpr std::uint64_t kMiB = 1024 * 1024;

// A number of bytes from a one-line cgroup file, or none for "max" or an unreadable file.
bool read_cgroup_bytes(const char* file, std::uint64_t& bytes) {
  std::ifstream in(file);
  std::string word;
  if (!(in >> word) || word == "max") return false;
  try {
    bytes = std::stoull(word);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

std::size_t available_memory_mib() {
  std::uint64_t available = std::numeric_limits<std::uint64_t>::max();
  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  std::uint64_t kib = 0;
  std::string unit;
  while (meminfo >> key >> kib >> unit)
    if (key == "MemAvailable:") available = kib * 1024;
  std::uint64_t limit = 0, used = 0;
  if (read_cgroup_bytes("/sys/fs/cgroup/memory.max", limit) && read_cgroup_bytes("/sys/fs/cgroup/memory.current", used))
    available = std::min(available, limit > used ? limit - used : 0);
  rlimit address_space{};
  if (getrlimit(RLIMIT_AS, &address_space) == 0 && address_space.rlim_cur != RLIM_INFINITY)
    available = std::min<std::uint64_t>(available, address_space.rlim_cur);
  return available == std::numeric_limits<std::uint64_t>::max() ? 0 : static_cast<std::size_t>(available / kMiB);
}

std::size_t automatic_memory_budget_mib() {
  const std::size_t available = available_memory_mib();
  if (available == 0) return 0;
  return std::max<std::size_t>(1, static_cast<std::size_t>(kAutomaticBudgetShare * static_cast<double>(available)));
}

double peak_resident_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // Linux gives KiB
}

}  // namespace penumbra

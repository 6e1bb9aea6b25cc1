// What the process may use and has used: the default memory budget follows the machine, so that a
// scene too large coarsens or stops with a clear error instead of meeting the kernel's OOM killer.
#pragma once

#include <cstddef>

namespace penumbra {

// The share of the memory available at the start of a bake that --memory-budget 0 resolves to.
constexpr double kAutomaticBudgetShare = 0.75;

// Memory this process could still take, in MiB: /proc/meminfo's MemAvailable, lowered to what the
// cgroup (a container's limit) and the address-space limit leave; 0 when none of them is readable.
std::size_t available_memory_mib();

// kAutomaticBudgetShare of available_memory_mib(), at least 1 MiB; 0 (no budget) when that is unknown.
std::size_t automatic_memory_budget_mib();

// The process's peak resident memory so far (getrusage's ru_maxrss), in MiB.
double peak_resident_mib();

}  // namespace penumbra

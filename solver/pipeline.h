// The whole solver in one call: scene -> effect plan -> hierarchy and links -> solution.
#pragma once

#include <string>

#include "solver/plan/effect_plan.h"
#include "solver/progress.h"
#include "solver/settings.h"
#include "solver/solution.h"

namespace penumbra {

// Checks settings (OptionError), plans, refines (coarsening if a budget is reached), solves, and
// returns the leaves, their conforming mesh and the statistics. Everything it returns is finite.
Solution solve_scene(const Scene& scene, const SolverSettings& settings, ProgressObserver* progress = nullptr,
                     EffectPlan* plan_out = nullptr);

void validate_settings(const SolverSettings& settings);

// The effect plan counted per link, a line for the bake to print: how many links need rays, and what
// the penumbra weight traces toward ("visibility: 212 of 5,480 links need rays ...; weighting: ...").
std::string effects_per_link_note(const SolveStats& stats, const EffectPlan& plan, const SolverSettings& settings);

// --memory-budget 0 made automatic: the MiB of automatic_memory_budget_mib() (solver/memory/memory.h).
void resolve_memory_budget(SolverSettings& settings);

}  // namespace penumbra

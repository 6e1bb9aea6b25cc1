// OUTDIR/stats.json: what the run did and cost, and each object's mean radiosity. Its "settings"
// holds every solver setting as given, by option name (solver_setting_table()); the top-level
// "eps" is the Feps refinement ended at, larger than the given one where a budget coarsened it.
#pragma once

#include <filesystem>

#include <nlohmann/json.hpp>

#include "solver/plan/effect_plan.h"
#include "solver/settings.h"
#include "solver/solution.h"

namespace penumbra {

nlohmann::json stats_json(const Solution& solution, const EffectPlan& plan, const SolverSettings& settings);

// Every solver setting by option name: numbers as numbers, the oracle and the choices as their names.
nlohmann::json settings_json(const SolverSettings& settings);
void write_json(const nlohmann::json& document, const std::filesystem::path& file);

}  // namespace penumbra

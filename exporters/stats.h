// OUTDIR/stats.json: what the run did and cost, and each object's mean radiosity.
#pragma once

#include <filesystem>

#include <nlohmann/json.hpp>

#include "solver/plan/effect_plan.h"
#include "solver/solution.h"

namespace penumbra {

nlohmann::json stats_json(const Solution& solution, const EffectPlan& plan);
void write_json(const nlohmann::json& document, const std::filesystem::path& file);

}  // namespace penumbra

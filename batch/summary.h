// OUTPUT/summary.json and summary.md: per scene its status, seconds, figures, outputs and, when it
// failed, why. A shard writes summary.shard-I-of-N.{json,md}; merging the N of them in OUTPUT gives
// the summary of the whole manifest.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "batch/manifest.h"
#include "batch/runner.h"

namespace penumbra {

// "summary", or "summary.shard-I-of-N" for a shard of more than one.
std::string summary_stem(Shard shard);

nlohmann::json summary_json(const Manifest& manifest, Shard shard, const std::vector<SceneResult>& results,
                            const std::string& version);

// Writes STEM.json and STEM.md in `output`, each under a temporary name renamed into place.
void write_summary(const std::filesystem::path& output, const std::string& stem, const nlohmann::json& summary);

// Removes STEM.json and STEM.md, so that an interrupted run leaves no earlier summary that looks like its own.
void remove_summary(const std::filesystem::path& output, const std::string& stem);

// The summary of the whole manifest from the shard summaries in `output`; throws InputError when
// one is missing, unreadable, or of another manifest or shard count.
nlohmann::json merge_shard_summaries(const std::filesystem::path& output);

// How many scenes of a summary failed.
std::size_t failed_scenes(const nlohmann::json& summary);

}  // namespace penumbra

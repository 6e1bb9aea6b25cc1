// `penumbra batch MANIFEST.json [options]`: bakes every scene a manifest lists (batch/, docs/batch.md)
// and writes OUTPUT/summary.json and summary.md; `penumbra batch --merge DIR` joins shard summaries.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

namespace penumbra {

struct BatchCommandOptions {
  std::string manifest;
  std::string merge;          // DIR: merge its shard summaries instead of baking
  int jobs = 1;
  std::string shard;          // "I/N"
  bool force = false;
  std::string blender = "blender";
  std::string progress = "auto";
};

void setup_batch(CLI::App& app, BatchCommandOptions& options);
// Returns the process exit code (6 when a scene failed); throws penumbra errors for main to report.
int run_batch_command(const BatchCommandOptions& options);

}  // namespace penumbra

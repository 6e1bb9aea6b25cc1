#include "plugin/batch_command.h"

#include <algorithm>
#include <chrono>
#include <thread>

#include <fmt/format.h>

#include "batch/manifest.h"
#include "batch/runner.h"
#include "batch/summary.h"
#include "plugin/bake_command.h"
#include "plugin/data_directory.h"
#include "plugin/progress_display.h"
#include "solver/errors.h"

namespace penumbra {
namespace {

// A scene failed: the summary says which and why.
constexpr int scene_failed_exit_code = 6;

// The settings a manifest may give: every option of `penumbra bake` but the scene, the output folder
// and the progress style, which the batch chooses.
std::vector<SettingSpec> bake_settings() {
  CLI::App scratch;
  BakeOptions options;
  setup_bake(scratch, options);
  std::vector<SettingSpec> settings;
  for (const CLI::Option* option : scratch.get_subcommand("bake")->get_options()) {
    const std::string name = option->get_lnames().empty() ? "" : option->get_lnames().front();
    if (name.empty() || name == "help" || name == "output" || name == "progress") continue;
    std::string key = name;
    std::replace(key.begin(), key.end(), '-', '_');
    const SettingKind kind = option->get_expected_max() == 0       ? SettingKind::flag
                             : option->get_type_name() == "FILE" ? SettingKind::file
                                                                  : SettingKind::value;
    settings.push_back({key, kind});
  }
  return settings;
}

class BatchDisplay : public BatchObserver {
 public:
  explicit BatchDisplay(ProgressDisplay& display) : display_(display) {}
  void finished(const SceneResult& result, std::size_t done, std::size_t total) override {
    if (result.status == "failed")
      display_.warn(fmt::format("{}: failed: {}", result.scene.name, result.message));
    else if (result.status == "skipped")
      display_.note(fmt::format("{}: skipped (up to date)", result.scene.name));
    else
      display_.note(fmt::format("{}: baked in {:.1f}s", result.scene.name, result.seconds));
    display_.update("batch", static_cast<double>(done), static_cast<double>(total));
  }
  bool cancelled() const override { return display_.cancelled(); }

 private:
  ProgressDisplay& display_;
};

}  // namespace

void setup_batch(CLI::App& app, BatchCommandOptions& o) {
  CLI::App* batch = app.add_subcommand("batch", "Bake every scene of a manifest (docs/batch.md), resumably, N at a time");
  batch->add_option("manifest", o.manifest, "JSON manifest: output folder, default settings, scenes")->type_name("FILE");
  batch->add_option("--merge", o.merge,
                    "instead of baking, merge the shard summaries in this folder (a manifest's output) into "
                    "summary.json and summary.md; fails if a shard's is missing")
      ->type_name("DIR");
  batch->add_option("--jobs", o.jobs, "bakes at a time; each bake's --threads defaults to the cores divided by this")
      ->capture_default_str();
  batch->add_option("--shard", o.shard,
                    "I/N: bake only scene k of the manifest with k mod N = I (I counts from 0), and write "
                    "summary.shard-I-of-N.json and .md");
  batch->add_flag("--force", o.force, "rebake every scene, even those whose stamp says they are up to date");
  batch->add_option("--blender", o.blender, "the Blender executable, for .blend scenes")->capture_default_str();
  add_progress_option(*batch, o.progress);
}

int run_batch_command(const BatchCommandOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  ProgressDisplay display(parse_progress_style(o.progress));
  if (!o.merge.empty() && !o.manifest.empty()) throw OptionError("batch: give a MANIFEST.json or --merge DIR, not both");
  if (!o.merge.empty()) {
    const nlohmann::json summary = merge_shard_summaries(o.merge);
    write_summary(o.merge, summary_stem(Shard{}), summary);
    display.done(o.merge, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    return failed_scenes(summary) > 0 ? scene_failed_exit_code : 0;
  }
  if (o.manifest.empty()) throw OptionError("batch: give a MANIFEST.json to bake, or --merge DIR");
  if (o.jobs < 1) throw OptionError(fmt::format("--jobs {} must be at least 1", o.jobs));
  const Shard shard = o.shard.empty() ? Shard{} : parse_shard(o.shard);
  const Manifest manifest = read_manifest(o.manifest, bake_settings());
  const std::string stem = summary_stem(shard);
  remove_summary(manifest.output, stem);

  const std::filesystem::path executable = own_executable();
  const BatchTools tools{executable, o.blender, data_directory(executable, "batch") / "blender_bake.py",
                         data_directory(executable, "blender_addon"), PENUMBRA_VERSION};
  RunOptions options;
  options.jobs = o.jobs;
  options.threads = std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / o.jobs);
  options.force = o.force;
  const std::vector<ManifestScene> scenes = shard_scenes(manifest.scenes, shard);
  BatchDisplay observer(display);
  display.update("batch", 0, static_cast<double>(scenes.size()));
  const std::vector<SceneResult> results = run_batch(manifest, scenes, tools, options, observer);
  const nlohmann::json summary = summary_json(manifest, shard, results, PENUMBRA_VERSION);
  write_summary(manifest.output, stem, summary);
  display.done(manifest.output.string(), std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return failed_scenes(summary) > 0 ? scene_failed_exit_code : 0;
}

}  // namespace penumbra

#include "batch/runner.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <memory>
#include <optional>
#include <system_error>
#include <thread>

#include <fmt/format.h>

#include "batch/fingerprint.h"
#include "solver/errors.h"
#include "study/subprocess.h"

namespace penumbra {
namespace fs = std::filesystem;
namespace {

using Json = nlohmann::json;

constexpr const char* stamp_name = "batch-stamp.json";
constexpr auto poll_interval = std::chrono::milliseconds(50);
constexpr auto grace_after_interrupt = std::chrono::seconds(10);  // then the children are killed

std::string setting_text(const Json& value) { return value.is_string() ? value.get<std::string>() : value.dump(); }

// The child's command line: `penumbra bake` with one option per setting, or Blender with the batch script.
std::vector<std::string> bake_command(const ManifestScene& scene, const fs::path& outdir, const BatchTools& tools, int threads) {
  Json settings = scene.settings;
  if (!settings.contains("threads") && threads > 0) settings["threads"] = threads;
  if (scene.kind == SceneKind::blend)
    return {tools.blender.string(), "-b", "--factory-startup", "-noaudio", "--python-exit-code", "1", scene.scene.string(), "--python",
            tools.blender_script.string(), "--", "--addon", tools.addon.string(), "--penumbra", tools.penumbra.string(),
            "--output", outdir.string(), "--baked", baked_blend(scene).string(), "--settings", settings.dump()};
  std::vector<std::string> argv{tools.penumbra.string(), "bake", scene.scene.string(), "-o", outdir.string(), "--progress", "json"};
  for (const auto& [key, value] : settings.items()) {
    if (value.is_boolean() && !value.get<bool>()) continue;
    argv.push_back(option_of_key(key));
    if (!value.is_boolean()) argv.push_back(setting_text(value));
  }
  return argv;
}

// The message of the child's last `{"event":"error"}` line (bake and the batch script both write one),
// else its last line.
std::string failure_message(const fs::path& log, int exit_code) {
  std::ifstream in(log);
  std::string line, message;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] != '{') continue;
    const Json event = Json::parse(line, nullptr, false);
    if (event.is_object() && event.value("event", "") == "error") message = event.value("message", "");
  }
  if (message.empty()) message = last_line(log);
  if (exit_code > 128 && exit_code < 128 + 65) return fmt::format("killed by signal {}; its last line: {}", exit_code - 128, message);
  return message;
}

std::vector<std::string> files_under(const fs::path& folder, const fs::path& output) {
  std::vector<std::string> files;
  std::error_code ignored;
  for (const auto& entry : fs::recursive_directory_iterator(folder, ignored))
    if (entry.is_regular_file() && entry.path().filename() != stamp_name)
      files.push_back(entry.path().lexically_relative(output).generic_string());
  std::sort(files.begin(), files.end());
  return files;
}

Json figures_of(const fs::path& stats_file) {
  std::ifstream in(stats_file);
  const Json stats = Json::parse(in, nullptr, false);
  if (!stats.is_object()) return Json::object();
  Json figures = Json::object();
  for (const char* key : {"patches", "elements", "leaves", "links", "rays", "iterations", "residual"})
    if (stats.contains(key)) figures[key] = stats[key];
  if (stats.contains("gather")) figures["gather"] = stats["gather"];
  if (stats.contains("warnings")) figures["warnings"] = stats["warnings"].size();
  return figures;
}

class SceneBake {
 public:
  SceneBake(const Manifest& manifest, const ManifestScene& scene, const BatchTools& tools)
      : scene_(scene),
        output_(manifest.output),
        outdir_(manifest.output / scene.name),
        fingerprint_(scene_fingerprint(scene, manifest.file.parent_path(), tools.version)) {
    result_.scene = scene;
    result_.log = fs::path(".logs/" + scene.name + ".log").generic_string();
  }

  // The result of a skip when the stamp matches and every output it lists exists.
  std::optional<SceneResult> skipped() const {
    std::ifstream in(outdir_ / stamp_name);
    const Json stamp = Json::parse(in, nullptr, false);
    if (!stamp.is_object() || stamp.value("fingerprint", "") != fingerprint_.digest || !stamp.contains("outputs")) return std::nullopt;
    SceneResult result = result_;
    for (const Json& file : stamp["outputs"]) {
      if (!fs::exists(output_ / file.get<std::string>())) return std::nullopt;
      result.outputs.push_back(file.get<std::string>());
    }
    result.status = "skipped";
    result.log.clear();
    result.figures = figures_of(outdir_ / "stats.json");
    return result;
  }

  void start(const BatchTools& tools, int threads) {
    const fs::path log = output_ / result_.log;
    std::error_code error;
    fs::create_directories(log.parent_path(), error);
    if (error) throw OutputError("cannot create " + log.parent_path().string() + ": " + error.message());
    fs::remove(log, error);
    child_ = std::make_unique<ChildProcess>(bake_command(scene_, outdir_, tools, threads), log, true);
  }

  ChildProcess& child() { return *child_; }

  SceneResult not_started(const std::string& why) const {
    SceneResult result = result_;
    result.status = "failed";
    result.exit_code = -1;
    result.message = why;
    return result;
  }

  SceneResult finish(const ProcessResult& process) {
    SceneResult result = result_;
    result.seconds = process.seconds;
    result.exit_code = process.exit_code;
    result.status = process.exit_code == 0 ? "baked" : "failed";
    if (process.exit_code != 0) {
      result.message = failure_message(output_ / result.log, process.exit_code);
      return result;
    }
    if (scene_.kind == SceneKind::blend && !fs::exists(baked_blend(scene_))) {
      result.status = "failed";
      result.message = fmt::format("Blender wrote no {}: {}", baked_blend(scene_).filename().string(), last_line(output_ / result.log));
      return result;
    }
    result.outputs = files_under(outdir_, output_);
    if (scene_.kind == SceneKind::blend) result.outputs.push_back(baked_blend(scene_).lexically_relative(output_).generic_string());
    result.figures = figures_of(outdir_ / "stats.json");
    try {
      const Json stamp{{"fingerprint", fingerprint_.digest}, {"inputs", fingerprint_.inputs}, {"outputs", result.outputs}};
      write_atomically(outdir_ / stamp_name, stamp.dump(2) + "\n");
    } catch (const OutputError& e) {
      result.status = "failed";
      result.message = e.what();
    }
    return result;
  }

 private:
  ManifestScene scene_;
  fs::path output_, outdir_;
  Fingerprint fingerprint_;
  SceneResult result_;
  std::unique_ptr<ChildProcess> child_;
};

// Asks every running child to stop, then kills those still running after the grace period.
void stop_all(const std::vector<std::unique_ptr<SceneBake>>& bakes, const std::vector<std::size_t>& running) {
  for (const std::size_t k : running) bakes[k]->child().interrupt();
  const auto deadline = std::chrono::steady_clock::now() + grace_after_interrupt;
  for (const std::size_t k : running) {
    ChildProcess& child = bakes[k]->child();
    while (!child.poll() && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(poll_interval);
    child.interrupt(true);
    child.wait();
  }
}

}  // namespace

void write_atomically(const fs::path& file, const std::string& text) {
  const fs::path partial = file.parent_path() / ("." + file.filename().string() + ".partial-" + std::to_string(getpid()));
  {
    std::ofstream out(partial, std::ios::binary);
    out << text;
    if (!out.flush()) throw OutputError("cannot write " + partial.string());
  }
  std::error_code error;
  fs::rename(partial, file, error);
  if (error) throw OutputError("cannot move " + partial.string() + " to " + file.string() + ": " + error.message());
}

fs::path baked_blend(const ManifestScene& scene) { return scene.scene.parent_path() / (scene.name + ".baked.blend"); }

std::vector<SceneResult> run_batch(const Manifest& manifest, const std::vector<ManifestScene>& scenes, const BatchTools& tools,
                                   const RunOptions& options, BatchObserver& observer) {
  std::error_code error;
  fs::create_directories(manifest.output, error);
  if (error) throw OutputError("cannot create " + manifest.output.string() + ": " + error.message());
  std::vector<std::optional<SceneResult>> results(scenes.size());
  std::vector<std::size_t> waiting;
  std::vector<std::unique_ptr<SceneBake>> bakes(scenes.size());
  std::size_t done = 0;
  for (std::size_t k = 0; k < scenes.size(); ++k) {
    bakes[k] = std::make_unique<SceneBake>(manifest, scenes[k], tools);
    results[k] = options.force ? std::nullopt : bakes[k]->skipped();
    if (results[k])
      observer.finished(*results[k], ++done, scenes.size());
    else
      waiting.push_back(k);
  }
  std::vector<std::size_t> running;
  std::size_t next = 0;
  while (next < waiting.size() || !running.empty()) {
    if (observer.cancelled()) {
      stop_all(bakes, running);
      throw Interrupted("interrupted: the bakes under way were stopped and wrote nothing; scenes baked before keep their results and stamps");
    }
    while (running.size() < static_cast<std::size_t>(options.jobs) && next < waiting.size()) {
      const std::size_t k = waiting[next++];
      try {
        bakes[k]->start(tools, options.threads);
        running.push_back(k);
      } catch (const OutputError&) {
        throw;
      } catch (const Error& e) {  // the program could not start (no Blender on PATH): this scene fails alone
        results[k] = bakes[k]->not_started(e.what());
        observer.finished(*results[k], ++done, scenes.size());
      }
    }
    for (auto k = running.begin(); k != running.end();) {
      if (const std::optional<ProcessResult> process = bakes[*k]->child().poll()) {
        results[*k] = bakes[*k]->finish(*process);
        observer.finished(*results[*k], ++done, scenes.size());
        k = running.erase(k);
      } else {
        ++k;
      }
    }
    std::this_thread::sleep_for(poll_interval);
  }
  std::vector<SceneResult> ordered;
  for (auto& result : results) ordered.push_back(std::move(*result));
  return ordered;
}

}  // namespace penumbra

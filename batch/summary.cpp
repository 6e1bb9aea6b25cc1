#include "batch/summary.h"

#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <system_error>

#include <fmt/format.h>

#include "batch/fingerprint.h"
#include "solver/errors.h"

namespace penumbra {
namespace fs = std::filesystem;
namespace {

using Json = nlohmann::json;

Json counts_of(const Json& scenes) {
  Json counts{{"baked", 0}, {"skipped", 0}, {"failed", 0}};
  for (const Json& scene : scenes) counts[scene["status"].get<std::string>()] = counts[scene["status"].get<std::string>()].get<int>() + 1;
  return counts;
}

// A table cell: no line breaks or '|' that would end it early.
std::string cell(std::string text) {
  for (char& c : text)
    if (c == '\n' || c == '\r') c = ' ';
  std::string escaped;
  for (const char c : text) escaped += c == '|' ? std::string("\\|") : std::string(1, c);
  return escaped;
}

std::string figure(const Json& figures, const char* key) {
  if (!figures.contains(key)) return "";
  return figures[key].is_number_float() ? fmt::format("{:.3g}", figures[key].get<double>()) : figures[key].dump();
}

std::string markdown(const Json& summary) {
  const Json& counts = summary["counts"];
  std::ostringstream out;
  out << "# Batch summary\n\n";
  out << fmt::format("Manifest `{}`, penumbra {}{}: {} baked, {} skipped, {} failed.\n\n", summary["manifest"].get<std::string>(),
                     summary["penumbra"].get<std::string>(),
                     summary["shard"].is_null() ? std::string()
                                                : fmt::format(", shard {} of {}", summary["shard"]["index"].get<int>(),
                                                              summary["shard"]["count"].get<int>()),
                     counts["baked"].get<int>(), counts["skipped"].get<int>(), counts["failed"].get<int>());
  out << "| scene | status | seconds | links | residual | outputs | message |\n|---|---|---|---|---|---|---|\n";
  for (const Json& scene : summary["scenes"]) {
    const std::string name = scene["name"].get<std::string>();
    std::string outputs;
    for (const Json& file : scene["outputs"]) {
      const std::string path = file.get<std::string>();
      outputs += fmt::format("{}[{}]({})", outputs.empty() ? "" : ", ", fs::path(path).filename().string(), path);
    }
    std::string message = scene["message"].get<std::string>();
    if (!scene["log"].get<std::string>().empty() && scene["status"] == "failed")
      message += fmt::format(" ([log]({}))", scene["log"].get<std::string>());
    out << fmt::format("| [{}]({}/) | {} | {:.2f} | {} | {} | {} | {} |\n", cell(name), name, scene["status"].get<std::string>(),
                       scene["seconds"].get<double>(), figure(scene["figures"], "links"), figure(scene["figures"], "residual"),
                       cell(outputs), cell(message));
  }
  return out.str();
}

}  // namespace

std::string summary_stem(Shard shard) {
  return shard.count == 1 ? "summary" : fmt::format("summary.shard-{}-of-{}", shard.index, shard.count);
}

Json summary_json(const Manifest& manifest, Shard shard, const std::vector<SceneResult>& results, const std::string& version) {
  Json scenes = Json::array();
  for (const SceneResult& r : results)
    scenes.push_back({{"index", r.scene.index}, {"name", r.scene.name}, {"scene", r.scene.written}, {"status", r.status},
                      {"seconds", r.seconds}, {"exit_code", r.exit_code}, {"message", r.message}, {"figures", r.figures},
                      {"outputs", r.outputs}, {"log", r.log}});
  return {{"penumbra", version},
          {"manifest", manifest.file.filename().string()},
          {"manifest_digest", file_digest(manifest.file)},
          {"manifest_scenes", manifest.scenes.size()},
          {"shard", shard.count == 1 ? Json() : Json{{"index", shard.index}, {"count", shard.count}}},
          {"counts", counts_of(scenes)},
          {"scenes", scenes}};
}

void write_summary(const fs::path& output, const std::string& stem, const Json& summary) {
  write_atomically(output / (stem + ".json"), summary.dump(2) + "\n");
  write_atomically(output / (stem + ".md"), markdown(summary));
}

void remove_summary(const fs::path& output, const std::string& stem) {
  std::error_code ignored;
  fs::remove(output / (stem + ".json"), ignored);
  fs::remove(output / (stem + ".md"), ignored);
}

Json merge_shard_summaries(const fs::path& output) {
  static const std::regex shard_name(R"(summary\.shard-(\d+)-of-(\d+)\.json)");
  std::map<int, std::map<int, fs::path>> by_count;  // N -> I -> file
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(output, error)) {
    std::smatch match;
    const std::string name = entry.path().filename().string();
    if (std::regex_match(name, match, shard_name)) by_count[std::stoi(match[2])][std::stoi(match[1])] = entry.path();
  }
  if (error) throw InputError(output.string(), 0, "cannot read the folder: " + error.message());
  if (by_count.empty()) throw InputError(output.string(), 0, "no shard summaries (summary.shard-I-of-N.json) to merge");
  if (by_count.size() > 1) {
    std::vector<int> counts;
    for (const auto& item : by_count) counts.push_back(item.first);
    throw InputError(output.string(), 0, fmt::format("shard summaries of different shard counts ({}): remove the stale ones", fmt::join(counts, ", ")));
  }
  const auto& [count, files] = *by_count.begin();
  std::vector<int> missing;
  for (int i = 0; i < count; ++i)
    if (!files.count(i)) missing.push_back(i);
  if (!missing.empty())
    throw InputError(output.string(), 0, fmt::format("shard {} of {} has no summary (summary.shard-{}-of-{}.json): has it run?",
                                                     fmt::join(missing, ", "), count, missing.front(), count));
  Json merged;
  std::map<std::size_t, Json> scenes;  // by manifest index
  for (const auto& [index, file] : files) {
    std::ifstream in(file);
    const Json shard = Json::parse(in, nullptr, false);
    if (!shard.is_object() || !shard.contains("scenes")) throw InputError(file.string(), 0, "not a shard summary");
    if (merged.is_null()) merged = shard;
    if (shard["manifest_digest"] != merged["manifest_digest"])
      throw InputError(file.string(), 0, "is the summary of another manifest (or of an earlier version of it) than shard 0's");
    for (const Json& scene : shard["scenes"]) scenes[scene["index"].get<std::size_t>()] = scene;
  }
  merged["scenes"] = Json::array();
  for (auto& item : scenes) merged["scenes"].push_back(std::move(item.second));
  if (merged["scenes"].size() != merged["manifest_scenes"].get<std::size_t>())
    throw InputError(output.string(), 0, fmt::format("the shard summaries hold {} scenes, the manifest {}", merged["scenes"].size(),
                                                     merged["manifest_scenes"].get<std::size_t>()));
  merged["shard"] = Json();
  merged["merged_shards"] = count;
  merged["counts"] = counts_of(merged["scenes"]);
  return merged;
}

std::size_t failed_scenes(const Json& summary) { return summary["counts"]["failed"].get<std::size_t>(); }

}  // namespace penumbra

// A batch manifest (docs/batch.md): the output folder, default settings, and the scenes, each with a
// unique name, an OBJ or .blend file and its own settings over the defaults. Settings are
// `penumbra bake` options, named with '_' for '-'.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace penumbra {

// How a bake option takes its value in a manifest: true/false, a number or word, or a file path
// (relative to the manifest's folder, and an input whose content the fingerprint hashes).
enum class SettingKind { flag, value, file };

struct SettingSpec {
  std::string key;  // the manifest's name: the option's, '-' written '_' ("vertex_colors", "min_area")
  SettingKind kind;
};

enum class SceneKind { obj, blend };

struct ManifestScene {
  std::size_t index = 0;          // position in the manifest's "scenes", from 0
  std::string name;               // the folder OUTPUT/NAME
  std::string written;            // "scene" as the manifest writes it, for the summary
  std::filesystem::path scene;    // resolved against the manifest's folder
  SceneKind kind = SceneKind::obj;
  nlohmann::json settings;        // the defaults overlaid by the scene's own; file values resolved
  std::vector<std::string> file_settings;  // the keys of settings whose value is a file
};

struct Manifest {
  std::filesystem::path file;
  std::filesystem::path output;   // resolved against the manifest's folder
  std::vector<ManifestScene> scenes;
};

// The settings a .blend scene can take: those the add-on's scene settings hold.
const std::vector<std::string>& blend_setting_keys();

// Reads and checks a manifest against the bake options it may set. Throws InputError naming the file
// (and the line, for JSON syntax) and, for a bad entry, the scene and the key.
Manifest read_manifest(const std::filesystem::path& file, const std::vector<SettingSpec>& settings);

// The bake option a manifest setting stands for: "vertex_colors" -> "--vertex-colors".
std::string option_of_key(const std::string& key);

// `--shard I/N`: scene k of the manifest, in order, belongs to shard k mod N; I counts from 0.
struct Shard {
  int index = 0;
  int count = 1;
};

// Parses "I/N" (0 <= I < N); throws OptionError.
Shard parse_shard(const std::string& text);
std::vector<ManifestScene> shard_scenes(const std::vector<ManifestScene>& scenes, Shard shard);

}  // namespace penumbra

#include "batch/manifest.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <fstream>
#include <iterator>
#include <map>
#include <set>

#include <fmt/format.h>

#include "solver/errors.h"

namespace penumbra {
namespace fs = std::filesystem;
namespace {

using Json = nlohmann::json;

std::string read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string(), 0, "cannot open the manifest");
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// nlohmann's message without its "[json.exception.parse_error.101] parse error at line 3, column 5: ".
std::string parse_message(const std::string& what) {
  const std::size_t colon = what.find(": ");
  return colon == std::string::npos ? what : what.substr(colon + 2);
}

class ManifestReader {
 public:
  ManifestReader(const fs::path& file, const std::vector<SettingSpec>& settings) : file_(file) {
    for (const SettingSpec& spec : settings) specs_.emplace(spec.key, spec.kind);
  }

  Manifest read() {
    const std::string text = read_text(file_);
    Json root;
    try {
      root = Json::parse(text);
    } catch (const Json::parse_error& e) {
      const std::size_t end = std::min<std::size_t>(e.byte, text.size());
      const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(end), '\n'));
      throw InputError(file_.string(), line, "not JSON: " + parse_message(e.what()));
    }
    if (!root.is_object()) fail("the manifest is a JSON object with \"output\", \"defaults\" and \"scenes\"");
    only_keys(root, {"output", "defaults", "scenes"}, "the manifest");
    Manifest manifest;
    manifest.file = file_;
    manifest.output = resolved(text_at(root, "output", "the manifest"));
    const Json defaults = root.value("defaults", Json::object());
    if (!defaults.is_object()) fail("\"defaults\" is an object of settings");
    check_settings(defaults, "\"defaults\"");
    if (!root.contains("scenes") || !root["scenes"].is_array() || root["scenes"].empty())
      fail("\"scenes\" is a non-empty list of {\"name\", \"scene\", \"settings\"}");
    std::set<std::string> names;
    for (const Json& entry : root["scenes"]) {
      ManifestScene scene = read_scene(entry, manifest.scenes.size(), defaults);
      if (!names.insert(scene.name).second) fail(fmt::format("two scenes are named '{}'", scene.name));
      manifest.scenes.push_back(std::move(scene));
    }
    return manifest;
  }

 private:
  [[noreturn]] void fail(const std::string& message) const { throw InputError(file_.string(), 0, message); }

  fs::path resolved(const std::string& path) const { return (file_.parent_path() / path).lexically_normal(); }

  std::string text_at(const Json& object, const char* key, const std::string& where) const {
    if (!object.contains(key) || !object[key].is_string() || object[key].get<std::string>().empty())
      fail(fmt::format("{}: \"{}\" is required, a non-empty string", where, key));
    return object[key].get<std::string>();
  }

  void only_keys(const Json& object, const std::set<std::string>& known, const std::string& where) const {
    for (const auto& item : object.items())
      if (!known.count(item.key()))
        fail(fmt::format("{}: unknown key '{}' (known: {})", where, item.key(), fmt::join(known, ", ")));
  }

  void check_settings(const Json& settings, const std::string& where) const {
    for (const auto& [key, value] : settings.items()) {
      const auto found = specs_.find(key);
      if (found == specs_.end()) {
        std::vector<std::string> known;
        for (const auto& spec : specs_) known.push_back(spec.first);
        fail(fmt::format("{}: unknown setting '{}' (known: {})", where, key, fmt::join(known, ", ")));
      }
      const bool fits = found->second == SettingKind::flag   ? value.is_boolean()
                        : found->second == SettingKind::file ? value.is_string()
                                                             : value.is_number() || value.is_string();
      if (!fits)
        fail(fmt::format("{}: setting '{}' takes {}", where, key,
                         found->second == SettingKind::flag   ? "true or false"
                         : found->second == SettingKind::file ? "a file path"
                                                              : "a number or a word"));
    }
  }

  ManifestScene read_scene(const Json& entry, std::size_t index, const Json& defaults) const {
    const std::string where = fmt::format("scenes[{}]", index);
    if (!entry.is_object()) fail(where + ": a scene is an object {\"name\", \"scene\", \"settings\"}");
    only_keys(entry, {"name", "scene", "settings"}, where);
    ManifestScene scene;
    scene.index = index;
    scene.name = text_at(entry, "name", where);
    const bool plain = std::all_of(scene.name.begin(), scene.name.end(), [](char c) {
      return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
    });
    if (!plain || scene.name[0] == '.')
      fail(fmt::format("{}: name '{}' is a folder name: letters, digits, '_', '-' and '.', not first", where, scene.name));
    if (scene.name.rfind("summary.", 0) == 0)
      fail(fmt::format("{}: name '{}' would stand where the summaries go: choose another", where, scene.name));
    const std::string scene_where = fmt::format("scene '{}'", scene.name);
    scene.written = text_at(entry, "scene", scene_where);
    scene.scene = resolved(scene.written);
    std::string extension = scene.scene.extension().string();
    std::transform(extension.begin(), extension.end(), extension.begin(), [](unsigned char c) { return std::tolower(c); });
    if (extension != ".obj" && extension != ".blend") fail(fmt::format("{}: '{}' is neither .obj nor .blend", scene_where, scene.written));
    scene.kind = extension == ".blend" ? SceneKind::blend : SceneKind::obj;
    const Json own = entry.value("settings", Json::object());
    if (!own.is_object()) fail(scene_where + ": \"settings\" is an object of settings");
    check_settings(own, scene_where);
    scene.settings = defaults;
    scene.settings.update(own);
    for (auto& [key, value] : scene.settings.items())
      if (specs_.at(key) == SettingKind::file) {
        value = resolved(value.get<std::string>()).string();
        scene.file_settings.push_back(key);
      }
    if (scene.kind == SceneKind::blend) {
      const std::vector<std::string>& takes = blend_setting_keys();
      for (const auto& item : scene.settings.items())
        if (std::find(takes.begin(), takes.end(), item.key()) == takes.end())
          fail(fmt::format("{}: a .blend is baked by the Blender add-on, which has no setting '{}' (it takes {})",
                           scene_where, item.key(), fmt::join(takes, ", ")));
    }
    return scene;
  }

  fs::path file_;
  std::map<std::string, SettingKind> specs_;
};

}  // namespace

const std::vector<std::string>& blend_setting_keys() {
  // blender_addon/blender/properties.py, PenumbraSceneSettings; batch/blender_bake.py sets them.
  static const std::vector<std::string> keys{"oracle", "eps", "T", "weighted_links", "samples", "threads", "vertex_colors", "lightmaps", "lightmap_res"};
  return keys;
}

Manifest read_manifest(const fs::path& file, const std::vector<SettingSpec>& settings) {
  return ManifestReader(file, settings).read();
}

std::string option_of_key(const std::string& key) {
  std::string option = "--" + key;
  std::replace(option.begin(), option.end(), '_', '-');
  return option;
}

Shard parse_shard(const std::string& text) {
  const std::size_t slash = text.find('/');
  Shard shard;
  const auto number = [&](std::size_t begin, std::size_t end, int& value) {
    const auto [stop, error] = std::from_chars(text.data() + begin, text.data() + end, value);
    return begin < end && error == std::errc() && stop == text.data() + end;
  };
  if (slash == std::string::npos || !number(0, slash, shard.index) || !number(slash + 1, text.size(), shard.count))
    throw OptionError(fmt::format("--shard '{}': expected I/N, e.g. 0/4 (I counts from 0)", text));
  if (shard.count < 1 || shard.index < 0 || shard.index >= shard.count)
    throw OptionError(fmt::format("--shard {}: I must be in 0..N-1 (it counts from 0) and N at least 1", text));
  return shard;
}

std::vector<ManifestScene> shard_scenes(const std::vector<ManifestScene>& scenes, Shard shard) {
  std::vector<ManifestScene> mine;
  for (const ManifestScene& scene : scenes)
    if (scene.index % static_cast<std::size_t>(shard.count) == static_cast<std::size_t>(shard.index)) mine.push_back(scene);
  return mine;
}

}  // namespace penumbra

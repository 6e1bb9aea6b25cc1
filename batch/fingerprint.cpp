#include "batch/fingerprint.h"

#include <fstream>

#include <fmt/format.h>

#include "solver/scene/scene.h"

namespace penumbra {
namespace fs = std::filesystem;

void Fnv1a64::add(std::string_view bytes) {
  for (const char c : bytes) {
    state_ ^= static_cast<unsigned char>(c);
    state_ *= 0x100000001b3ULL;
  }
}

std::string Fnv1a64::hex() const { return fmt::format("{:016x}", state_); }

std::string file_digest(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return "missing";
  Fnv1a64 hash;
  char buffer[1 << 16];
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) hash.add(std::string_view(buffer, static_cast<std::size_t>(in.gcount())));
  return hash.hex();
}

Fingerprint scene_fingerprint(const ManifestScene& scene, const fs::path& manifest_folder, const std::string& penumbra_version) {
  // Each input is hashed under its role, not its path: where a file lies does not change the bake.
  std::vector<std::pair<std::string, fs::path>> inputs{{"scene", scene.scene}};
  std::error_code ignored;  // a missing OBJ has no libraries: its bake fails and says so
  if (scene.kind == SceneKind::obj && fs::is_regular_file(scene.scene, ignored))
    for (const fs::path& library : material_libraries(scene.scene)) inputs.emplace_back("mtllib " + library.filename().string(), library);
  nlohmann::json settings = scene.settings;
  settings.erase("threads");
  for (const std::string& key : scene.file_settings) {
    inputs.emplace_back(key, settings[key].get<std::string>());
    settings.erase(key);
  }
  Fingerprint fingerprint;
  Fnv1a64 hash;
  hash.add("penumbra " + penumbra_version + "\n");
  hash.add("settings " + settings.dump() + "\n");
  for (const auto& [role, file] : inputs) {
    const std::string digest = file_digest(file);
    hash.add(role + " " + digest + "\n");
    fingerprint.inputs[file.lexically_relative(manifest_folder).generic_string()] = digest;
  }
  fingerprint.digest = hash.hex();
  return fingerprint;
}

}  // namespace penumbra

#include "study/reference_cache.h"

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iterator>

#include <fmt/format.h>

namespace penumbra {
namespace fs = std::filesystem;
namespace {

std::string file_bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::uint64_t fnv1a(const std::string& bytes) {
  std::uint64_t hash = 1469598103934665603ull;
  for (unsigned char c : bytes) hash = (hash ^ c) * 1099511628211ull;
  return hash;
}

}  // namespace

fs::path cache_directory(const std::string& given) {
  if (!given.empty()) return given;
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) return fs::path(xdg) / "penumbra";
  if (const char* home = std::getenv("HOME"); home && *home) return fs::path(home) / ".cache" / "penumbra";
  return fs::temp_directory_path() / "penumbra-cache";
}

std::string cached_reference_name(const fs::path& penumbra, const fs::path& scene, const std::string& settings) {
  std::string key = file_bytes(penumbra) + file_bytes(scene);
  for (const auto& entry : fs::directory_iterator(scene.parent_path().empty() ? fs::path(".") : scene.parent_path()))
    if (entry.path().extension() == ".mtl") key += file_bytes(entry.path());
  return fmt::format("reference-{:016x}.csv", fnv1a(key + settings));
}

}  // namespace penumbra

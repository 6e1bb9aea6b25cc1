// libFuzzer target for the scene loader: any input either loads into a scene that satisfies the
// invariants everything downstream relies on, or is rejected with a penumbra::Error. The input is an
// OBJ, optionally followed by "\n#MTL\n" and an MTL that the OBJ can name as `mtllib f.mtl`.
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "solver/plan/effect_plan.h"
#include "solver/errors.h"
#include "solver/scene/scene.h"

namespace {

namespace fs = std::filesystem;

void require(bool condition, const char* invariant) {
  if (condition) return;
  std::fprintf(stderr, "scene invariant violated: %s\n", invariant);
  std::abort();
}

bool finite(const penumbra::Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// One private directory per process, reused for every input.
const fs::path& work_dir() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / ("penumbra_scene_fuzzer_" + std::to_string(getpid()));
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

void write(const fs::path& file, const std::string& text) { std::ofstream(file, std::ios::binary) << text; }

void check(const penumbra::Scene& scene) {
  require(!scene.patches.empty(), "a loaded scene has a patch");
  require(scene.has_emitter(), "a loaded scene has an emitter");
  for (const penumbra::Material& m : scene.materials) {
    for (int c = 0; c < 3; ++c) {
      require(m.reflectance[c] >= 0 && m.reflectance[c] < 1, "reflectance in [0, 1)");
      require(std::isfinite(m.emission[c]) && m.emission[c] >= 0, "emission finite and non-negative");
    }
  }
  for (const penumbra::Vec3& p : scene.positions) require(finite(p), "finite vertex positions");
  for (const penumbra::Patch& p : scene.patches) {
    require(p.corner_count == 3 || p.corner_count == 4, "3 or 4 corners");
    for (int i = 0; i < p.corner_count; ++i) require(finite(p.corners[i]), "finite corners");
    require(std::isfinite(p.area) && p.area > 0, "area finite and positive");
    require(std::abs(glm::length(p.normal) - 1) < 1e-9, "unit normal");
    require(p.material >= 0 && p.material < static_cast<int>(scene.materials.size()), "material index in range");
    require(p.object >= 0 && p.object < static_cast<int>(scene.objects.size()), "object index in range");
  }
  require(finite(scene.bounds_min) && finite(scene.bounds_max) && std::isfinite(scene.size()), "finite bounds");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  const std::string marker = "\n#MTL\n";
  const std::size_t split = input.find(marker);
  const fs::path obj = work_dir() / "f.obj", mtl = work_dir() / "f.mtl";
  write(obj, input.substr(0, split));
  if (split != std::string::npos)
    write(mtl, input.substr(split + marker.size()));
  else
    fs::remove(mtl);
  try {
    const penumbra::Scene scene = penumbra::load_obj(obj);
    check(scene);
    const penumbra::EffectPlan plan = penumbra::plan_effects(scene, true);
    require(plan.channels == 1 || plan.channels == 3, "1 or 3 channels");
  } catch (const penumbra::Error&) {
    // Rejected input, reported with its file and line: what malformed scenes should get.
  }
  return 0;
}

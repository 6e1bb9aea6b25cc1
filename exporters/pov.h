// POV-Ray 3.7 scene of the baked solution: emission-only surfaces, no light sources, since the baked
// light is all the light. Vertex-colour mode (mesh2 with texture_list) or lightmap mode (uv_mapping
// with the EXR lightmaps).
#pragma once

#include <filesystem>
#include <optional>

#include "exporters/lightmap.h"
#include "solver/solution.h"

namespace penumbra {

struct Camera {
  Vec3 position{0.0};
  Vec3 direction{0, 0, 1};  // view direction in the scene's frame (OBJ, right-handed, y up)
  Vec3 up{0, 1, 0};
  double vertical_fov_degrees = 40;
};

struct PovOptions {
  std::optional<Camera> camera;  // absent: framed automatically around the scene
  double exposure = 1;           // displayed value = radiance (B/pi) x exposure
  int width = 512, height = 512;
};

// Writes OUTDIR/scene.pov and OUTDIR/scene.inc. With an atlas, lightmap mode (the EXRs must be written
// by write_lightmaps into the same directory); without, vertex-colour mode from solution.mesh.
void write_pov_scene(const Solution& solution, const PovOptions& options, const LightmapAtlas* atlas,
                     const std::filesystem::path& output_dir);

}  // namespace penumbra

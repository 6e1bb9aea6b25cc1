// `penumbra bake SCENE.obj -o OUTDIR [options]`: solve a scene and write what renderers import.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "exporters/lightmap.h"
#include "exporters/pov.h"
#include "plugin/solver_options.h"

namespace penumbra {

struct BakeOptions {
  std::string scene;            // the OBJ file
  std::string outdir;           // results, replaced as a whole when the run succeeds
  SolverOptions solver;
  std::string probe;            // CSV of points x,y,z,nx,ny,nz: writes OUTDIR/probe.csv
  bool vertex_colors = false;   // OUTDIR/mesh.ply and OUTDIR/mesh.gltf (vertex colours)
  bool lightmaps = false;       // OUTDIR/lightmaps/<object>.exr and OUTDIR/<scene>_lightmapped.obj
  LightmapOptions lightmap;
  bool pov = false;             // OUTDIR/scene.pov (+ scene.inc): lightmap mode with --lightmaps
  std::string camera;           // JSON: position, look_direction, up, vertical_fov_degrees
  double exposure = 1;          // display scale of exported colours
  std::string progress = "auto";
};

void setup_bake(CLI::App& app, BakeOptions& options);
// Returns the process exit code; throws penumbra errors for main to report.
int run_bake(const BakeOptions& options);

Camera read_camera(const std::string& file);

}  // namespace penumbra

// Lightmaps: one linear RGB EXR per object, over the OBJ's own UVs when they are valid, otherwise over
// an atlas Penumbra generates (charts of connected near-coplanar faces, packed with gutters).
//
// UV convention (OBJ, Blender, POV-Ray): UV (0,0) is the bottom-left corner of the image and v points
// up, so texel row 0 of the EXR (its top row) holds v near 1. Texel (column i, row r) covers
// u in [i/W, (i+1)/W] and v in [1-(r+1)/H, 1-r/H]; its centre is at ((i+0.5)/W, 1-(r+0.5)/H).
//
// The stages live in exporters/lightmap/: the atlas (UV validation, charts, packing), the rasteriser
// (texels at their centres, dilation) and the writers (EXR, lightmapped OBJ/MTL).
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "solver/progress.h"
#include "solver/solution.h"

namespace penumbra {

struct LightmapOptions {
  double texel_density = 0;  // texels per scene unit in generated atlases; 0 = derive from resolution
  int resolution = 512;      // longest side of each object's lightmap when texel_density is 0, and
                             // the side of square lightmaps over the OBJ's own UVs; in [16, 16384]
  int gutter = 3;            // empty texels on every side of each generated chart, at least 2, so
                             // bilinear lookups and dilation never reach a neighbouring chart
};

struct ObjectLightmap {
  int object = 0;
  std::string file;          // relative to the output directory: lightmaps/<object>.exr
  int width = 0, height = 0;
  bool generated_uvs = false;  // true when Penumbra made the atlas (the OBJ's vt were absent or invalid)
  int chart_count = 0;         // charts of the generated atlas; 0 over the OBJ's own UVs
  double texel_density = 0;    // texels per scene unit of the generated atlas; 0 over the OBJ's UVs
  int gutter = 0;              // empty texels around each generated chart; 0 over the OBJ's UVs
};

struct LightmapAtlas {
  std::vector<std::array<Vec2, 4>> patch_uv;  // per patch corner, in [0,1]^2 of its object's lightmap
  std::vector<int> patch_chart;               // chart of each patch within its object; -1 over OBJ UVs
                                              // and for patches of objects without a lightmap
  std::vector<ObjectLightmap> objects;        // one per object that has area
};

// Validates every object's OBJ UVs (present on every face, in [0,1], not degenerate, no two faces
// overlapping) and keeps them, or generates an atlas and warns why. Objects without area get no
// lightmap and a warning. Throws OptionError for options out of range or an atlas beyond 16384
// texels a side.
LightmapAtlas build_lightmap_atlas(const Scene& scene, const LightmapOptions& options,
                                   std::vector<std::string>* warnings);

// Writes OUTDIR/lightmaps/<object>.exr for every object of the atlas: each covered texel is the
// solution's radiosity_at at the texel's centre on the surface;
// empty texels are dilated from their covered neighbours and the rest take the object's mean, so
// bilinear lookups never pull in black. Reports its texel rows as phase "lightmaps" (progress may be
// null). Throws NumericalError on a non-finite value, OutputError when a file cannot be written and
// Interrupted once the user asked to stop.
void write_lightmaps(const Solution& solution, const LightmapAtlas& atlas,
                     const std::filesystem::path& output_dir, ProgressObserver* progress = nullptr);

// The scene again as OBJ with the atlas UVs as vt (OUTDIR/<scene>_lightmapped.obj, MTL alongside):
// `o` per object with its lightmap named in a comment, `usemtl` per material, f v/vt. Materials are
// shared by objects, so the MTL holds only Kd and Ke. Throws OutputError when it cannot be written.
void write_lightmapped_obj(const Scene& scene, const LightmapAtlas& atlas,
                           const std::filesystem::path& file);

}  // namespace penumbra

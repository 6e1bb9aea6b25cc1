// Rasterising one object's lightmap: texels read from the solution at their centres, then
// the empty texels dilated so that bilinear lookups never pull in black.
#pragma once

#include <cstdint>
#include <vector>

#include "exporters/lightmap.h"

namespace penumbra::lightmaps {

struct LightmapImage {
  int width = 0, height = 0;
  std::vector<Rgb> texels;        // row y = 0 at the bottom (v = 0)
  std::vector<std::uint8_t> covered;
};

// Every texel that one of the object's faces touches is the solution's radiosity_at at the texel's
// centre, read on the face under it (or at the nearest point of a face touching the texel); other
// texels stay black and uncovered. Each finished row counts one unit of `rows`.
LightmapImage render_object(const Solution& solution, const LightmapAtlas& atlas, const ObjectLightmap& lightmap,
                            PhaseCounter& rows);

// Fills the gutter ring by ring from the average of filled neighbours (rings past the gutter width
// close the gap between two charts from both sides), then every texel still empty with `mean`.
void dilate(LightmapImage& image, int rings, const Rgb& mean);

}  // namespace penumbra::lightmaps

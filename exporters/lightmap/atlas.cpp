// The atlas stage: each object's lightmap over its own OBJ UVs when they pass validation, otherwise
// over generated charts packed into an image; file names, image sizes and the options' limits.
#include "exporters/lightmap.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>

#include <fmt/format.h>

#include "exporters/lightmap/charts.h"
#include "exporters/lightmap/packing.h"
#include "exporters/lightmap/uv_geometry.h"
#include "exporters/lightmap/uv_validation.h"
#include "solver/errors.h"

namespace penumbra {

using namespace lightmaps;

namespace {

constexpr int kMinLightmapSide = 16;
constexpr int kMaxLightmapSide = 16384;

std::vector<int> object_patches(const Scene& scene, int object) {
  std::vector<int> patches;
  for (std::size_t p = 0; p < scene.patches.size(); ++p) {
    if (scene.patches[p].object == object) patches.push_back(static_cast<int>(p));
  }
  return patches;
}

std::string sanitised_file_stem(const std::string& name, int object) {
  std::string stem;
  for (char c : name) {
    const bool allowed = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                         c == '_' || c == '.' || c == '-';
    stem += allowed ? c : '_';
  }
  if (stem.empty() || stem.find_first_not_of('.') == std::string::npos) stem = fmt::format("object{}", object);
  return stem;
}

std::string lowercase(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

void check_options(const LightmapOptions& options) {
  if (!std::isfinite(options.texel_density) || options.texel_density < 0) {
    throw OptionError(fmt::format("lightmap texel density must be 0 or a positive number, got {}",
                                  options.texel_density));
  }
  if (options.resolution < kMinLightmapSide || options.resolution > kMaxLightmapSide) {
    throw OptionError(fmt::format("lightmap resolution must be in [{}, {}], got {}", kMinLightmapSide,
                                  kMaxLightmapSide, options.resolution));
  }
  if (options.gutter < kMinGutter || 2 * options.gutter >= options.resolution) {
    throw OptionError(fmt::format("lightmap gutter must be at least 2 texels and leave room in a {}-texel "
                                  "lightmap, got {}", options.resolution, options.gutter));
  }
}

// Generates the atlas of one object: fills the UVs and chart of its patches and its image size.
void generate_atlas(const Scene& scene, const std::vector<int>& patches, const LightmapOptions& options,
                    ObjectLightmap& lightmap, LightmapAtlas& atlas, std::vector<std::string>* warnings) {
  const std::vector<Chart> charts = build_charts(scene, patches);
  const std::string& name = scene.objects[lightmap.object].name;
  const int gutter = options.gutter;
  double density = options.texel_density;
  Packing packing;
  double largest_extent = 0;
  for (const Chart& chart : charts) largest_extent = std::max({largest_extent, chart.extent().x, chart.extent().y});
  if (density * largest_extent > kMaxLightmapSide) {
    throw OptionError(fmt::format("object '{}': texel density {} gives a chart of {:.0f} texels, beyond {} a side",
                                  name, density, density * largest_extent, kMaxLightmapSide));
  }
  if (density > 0) {
    int widest = 0;
    double rectangle_area = 0;
    for (const Chart& chart : charts) {
      const glm::ivec2 size = chart_rectangle(chart, density, gutter);
      widest = std::max(widest, size.x);
      rectangle_area += static_cast<double>(size.x) * size.y;
    }
    // Shelves about as wide as a square holding every rectangle.
    const int shelf_width = std::max(widest, static_cast<int>(std::ceil(std::sqrt(rectangle_area))));
    packing = pack_charts(charts, density, gutter, shelf_width);
  } else {
    int side = options.resolution;
    while ((density = fitting_density(charts, gutter, side)) == 0 && side < kMaxLightmapSide) {
      side = std::min(2 * side, kMaxLightmapSide);
    }
    if (density == 0) {
      throw OptionError(fmt::format("object '{}': its {} charts do not fit a {}-texel lightmap", name,
                                    charts.size(), kMaxLightmapSide));
    }
    packing = pack_charts(charts, density, gutter, side);
    if (side != options.resolution && warnings != nullptr) {
      warnings->push_back(fmt::format("object '{}': its {} charts do not fit a {}-texel lightmap; it is {}x{}",
                                      name, charts.size(), options.resolution, packing.width, packing.height));
    }
  }
  if (packing.width > kMaxLightmapSide || packing.height > kMaxLightmapSide) {
    throw OptionError(fmt::format("object '{}': texel density {} gives a {}x{} lightmap, beyond {} texels a side",
                                  name, density, packing.width, packing.height, kMaxLightmapSide));
  }
  lightmap.width = packing.width;
  lightmap.height = packing.height;
  lightmap.generated_uvs = true;
  lightmap.chart_count = static_cast<int>(charts.size());
  lightmap.texel_density = density;
  lightmap.gutter = gutter;
  const Vec2 image(packing.width, packing.height);
  for (std::size_t c = 0; c < charts.size(); ++c) {
    const Chart& chart = charts[c];
    const Vec2 offset = Vec2(packing.origin[c]) + Vec2(gutter);
    for (int p : chart.patches) {
      const Patch& patch = scene.patches[p];
      atlas.patch_chart[p] = static_cast<int>(c);
      for (int k = 0; k < patch.corner_count; ++k) {
        atlas.patch_uv[p][k] = (offset + (chart.project(patch.corners[k]) - chart.min) * density) / image;
      }
    }
  }
}

}  // namespace

LightmapAtlas build_lightmap_atlas(const Scene& scene, const LightmapOptions& options,
                                   std::vector<std::string>* warnings) {
  check_options(options);
  LightmapAtlas atlas;
  atlas.patch_uv.assign(scene.patches.size(), std::array<Vec2, 4>{});
  atlas.patch_chart.assign(scene.patches.size(), -1);
  std::set<std::string> used_files;
  for (std::size_t o = 0; o < scene.objects.size(); ++o) {
    const int object = static_cast<int>(o);
    const std::string& name = scene.objects[o].name;
    const std::vector<int> patches = object_patches(scene, object);
    double area = 0;
    for (int p : patches) area += scene.patches[p].area;
    if (patches.empty() || !(area > 0)) {
      if (warnings != nullptr) warnings->push_back(fmt::format("object '{}': no surface with area, no lightmap", name));
      continue;
    }
    ObjectLightmap lightmap;
    lightmap.object = object;
    const std::string stem = sanitised_file_stem(name, object);
    std::string unique = stem;
    for (int n = 2; used_files.count(lowercase(unique)) > 0; ++n) unique = fmt::format("{}_{}", stem, n);
    used_files.insert(lowercase(unique));
    lightmap.file = "lightmaps/" + unique + ".exr";

    bool absent = false;
    const std::string problem = uv_problem(scene, patches, &absent);
    if (problem.empty()) {
      double uv_area = 0;
      for (int p : patches) {
        const Patch& patch = scene.patches[p];
        atlas.patch_uv[p] = patch.uv;
        for (int half = 0; half < triangle_count(patch); ++half) {
          const std::array<int, 3> c = triangle_corners(half);
          uv_area += std::abs(signed_area({patch.uv[c[0]], patch.uv[c[1]], patch.uv[c[2]]}));
        }
      }
      int side = options.resolution;
      if (options.texel_density > 0) {
        side = static_cast<int>(std::ceil(options.texel_density * std::sqrt(area / uv_area)));
        if (side > kMaxLightmapSide) {
          throw OptionError(fmt::format("object '{}': texel density {} gives a {}-texel lightmap, beyond {}",
                                        name, options.texel_density, side, kMaxLightmapSide));
        }
        side = std::max(side, kMinLightmapSide);
      }
      lightmap.width = lightmap.height = side;
    } else {
      if (!absent && warnings != nullptr) {
        warnings->push_back(fmt::format("object '{}': {}, generating a lightmap atlas", name, problem));
      }
      generate_atlas(scene, patches, options, lightmap, atlas, warnings);
    }
    atlas.objects.push_back(std::move(lightmap));
  }
  return atlas;
}

}  // namespace penumbra

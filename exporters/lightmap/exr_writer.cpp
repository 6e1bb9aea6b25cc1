// The EXR writer: each object's lightmap rasterised, dilated and written as a linear RGB float EXR.
#include "exporters/lightmap.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <system_error>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>
#include <fmt/format.h>

#include "exporters/lightmap/packing.h"
#include "exporters/lightmap/rasteriser.h"
#include "solver/errors.h"

namespace penumbra {
namespace {

namespace fs = std::filesystem;

void write_exr(const fs::path& file, const lightmaps::LightmapImage& image, const std::string& object_name) {
  // EXR rows run top to bottom: the top row is v near 1.
  std::vector<float> pixels(static_cast<std::size_t>(image.width) * image.height * 3);
  for (int row = 0; row < image.height; ++row) {
    const int y = image.height - 1 - row;
    for (int x = 0; x < image.width; ++x) {
      const Rgb& value = image.texels[static_cast<std::size_t>(y) * image.width + x];
      if (!std::isfinite(value.x) || !std::isfinite(value.y) || !std::isfinite(value.z)) {
        throw NumericalError(fmt::format("lightmap of object '{}': non-finite radiosity at texel ({}, {})",
                                         object_name, x, row));
      }
      float* out = &pixels[(static_cast<std::size_t>(row) * image.width + x) * 3];
      out[0] = static_cast<float>(value.x);
      out[1] = static_cast<float>(value.y);
      out[2] = static_cast<float>(value.z);
    }
  }
  // OpenEXR directly: the writer needs nothing else, and the command line stays quick to start.
  try {
    Imf::Header header(image.width, image.height);
    header.compression() = Imf::ZIP_COMPRESSION;
    Imf::FrameBuffer frame;
    const char* channels[3] = {"R", "G", "B"};
    for (int c = 0; c < 3; ++c) {
      header.channels().insert(channels[c], Imf::Channel(Imf::FLOAT));
      frame.insert(channels[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(pixels.data() + c),
                                           3 * sizeof(float), 3 * sizeof(float) * image.width));
    }
    Imf::OutputFile output(file.string().c_str(), header);
    output.setFrameBuffer(frame);
    output.writePixels(image.height);
  } catch (const std::exception& e) {
    throw OutputError(fmt::format("{}: cannot write: {}", file.string(), e.what()));
  }
}

}  // namespace

void write_lightmaps(const Solution& solution, const LightmapAtlas& atlas, const fs::path& output_dir, ProgressObserver* progress) {
  if (solution.scene == nullptr) throw NumericalError("solution has no scene");
  const Scene& scene = *solution.scene;
  if (atlas.patch_uv.size() != scene.patches.size()) {
    throw NumericalError(fmt::format("lightmap atlas has UVs for {} patches, the scene has {}",
                                     atlas.patch_uv.size(), scene.patches.size()));
  }
  std::error_code error;
  fs::create_directories(output_dir / "lightmaps", error);
  if (error) {
    throw OutputError(fmt::format("{}: cannot create the directory: {}", (output_dir / "lightmaps").string(),
                                  error.message()));
  }
  std::size_t rows = 0;
  for (const ObjectLightmap& lightmap : atlas.objects) rows += lightmap.height;
  PhaseCounter counter(progress, "lightmaps", rows);
  for (const ObjectLightmap& lightmap : atlas.objects) {
    const std::string& name = scene.objects.at(lightmap.object).name;
    lightmaps::LightmapImage image = lightmaps::render_object(solution, atlas, lightmap, counter);
    Rgb mean = solution.object_mean_radiosity(lightmap.object);
    lightmaps::dilate(image, std::max(lightmap.gutter, lightmaps::kMinGutter) + 2, mean);
    write_exr(output_dir / lightmap.file, image, name);
  }
}

}  // namespace penumbra

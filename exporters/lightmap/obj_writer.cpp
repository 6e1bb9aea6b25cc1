// The lightmapped OBJ writer: the scene again with each object's atlas UVs as vt, and an MTL of its
// materials' Kd and Ke.
#include "exporters/lightmap.h"

#include <cctype>
#include <fstream>
#include <map>
#include <tuple>
#include <utility>

#include <fmt/format.h>

#include "solver/errors.h"

namespace penumbra {
namespace {

namespace fs = std::filesystem;

std::string mtl_name(const Material& material, std::size_t index) {
  std::string name = material.name;
  for (char& c : name) {
    if (std::isspace(static_cast<unsigned char>(c))) c = '_';
  }
  return name.empty() ? fmt::format("material{}", index) : name;
}


}  // namespace

void write_lightmapped_obj(const Scene& scene, const LightmapAtlas& atlas, const fs::path& file) {
  if (atlas.patch_uv.size() != scene.patches.size()) {
    throw NumericalError(fmt::format("lightmap atlas has UVs for {} patches, the scene has {}",
                                     atlas.patch_uv.size(), scene.patches.size()));
  }
  fs::path mtl_file = file;
  mtl_file.replace_extension(".mtl");
  std::ofstream mtl(mtl_file);
  if (!mtl) throw OutputError(fmt::format("{}: cannot open for writing", mtl_file.string()));
  mtl << "# Materials of the lightmapped scene (the light is in the lightmaps named in the OBJ)\n";
  for (std::size_t m = 0; m < scene.materials.size(); ++m) {
    const Material& material = scene.materials[m];
    mtl << fmt::format("newmtl {}\nKd {} {} {}\n", mtl_name(material, m), material.reflectance.x,
                       material.reflectance.y, material.reflectance.z);
    if (material.is_emitter()) {
      mtl << fmt::format("Ke {} {} {}\n", material.emission.x, material.emission.y, material.emission.z);
    }
    mtl << "\n";
  }
  mtl.close();
  if (!mtl) throw OutputError(fmt::format("{}: cannot write", mtl_file.string()));

  std::ofstream obj(file);
  if (!obj) throw OutputError(fmt::format("{}: cannot open for writing", file.string()));
  obj << fmt::format("# {} with lightmap UVs\nmtllib {}\n", scene.path.empty() ? "scene" : scene.path,
                     mtl_file.filename().string());
  std::size_t vertex_base = 1, uv_base = 1;
  for (const ObjectLightmap& lightmap : atlas.objects) {
    obj << fmt::format("\no {}\n# lightmap {}\n", scene.objects.at(lightmap.object).name, lightmap.file);
    std::map<std::tuple<double, double, double>, std::size_t> vertices;
    std::map<std::pair<double, double>, std::size_t> uvs;
    std::string faces;
    int current_material = -1;
    for (std::size_t p = 0; p < scene.patches.size(); ++p) {
      const Patch& patch = scene.patches[p];
      if (patch.object != lightmap.object) continue;
      if (patch.material != current_material) {
        current_material = patch.material;
        faces += fmt::format("usemtl {}\n", mtl_name(scene.materials.at(patch.material), patch.material));
      }
      faces += "f";
      for (int c = 0; c < patch.corner_count; ++c) {
        const Vec3& position = patch.corners[c];
        const auto [vertex, new_vertex] =
            vertices.emplace(std::make_tuple(position.x, position.y, position.z), vertex_base + vertices.size());
        if (new_vertex) obj << fmt::format("v {} {} {}\n", position.x, position.y, position.z);
        const Vec2& uv = atlas.patch_uv[p][c];
        const auto [texcoord, new_uv] = uvs.emplace(std::make_pair(uv.x, uv.y), uv_base + uvs.size());
        if (new_uv) obj << fmt::format("vt {} {}\n", uv.x, uv.y);
        faces += fmt::format(" {}/{}", vertex->second, texcoord->second);
      }
      faces += "\n";
    }
    obj << faces;
    vertex_base += vertices.size();
    uv_base += uvs.size();
  }
  obj.close();
  if (!obj) throw OutputError(fmt::format("{}: cannot write", file.string()));
}

}  // namespace penumbra

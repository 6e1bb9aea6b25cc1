// The scene as Penumbra sees it: planar patches (triangles and planar convex quads) with a material
// and an object each. Everything downstream (effect plan, hierarchy, solution, exporters) reads this.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "solver/math/vec.h"

namespace penumbra {

struct Material {
  std::string name;
  Rgb reflectance{0.5};  // OBJ Kd, each channel in [0, 1)
  Rgb emission{0.0};     // OBJ Ke: emitted radiosity (Cycles' Emission strength 1 of colour Ke)
  int line = 0;          // line of `newmtl` in the MTL file, 0 for the default material
  bool is_emitter() const { return emission.x > 0 || emission.y > 0 || emission.z > 0; }
};

struct Object {
  std::string name;  // from OBJ `o` (or `g` when there is no `o`)
};

// A planar patch: the root of one element tree. Corners are counter-clockwise seen from the front.
struct Patch {
  std::array<Vec3, 4> corners{};
  int corner_count = 3;                // 3 or 4
  std::array<int, 4> vertex_ids{};     // indices into Scene::positions, for welding across patches
  std::array<Vec2, 4> uv{};            // OBJ vt, when has_uv
  bool has_uv = false;
  Vec3 normal{0.0};                    // unit front normal
  double area = 0.0;
  int material = 0;
  int object = 0;
  int line = 0;                        // the OBJ `f` line it came from

  Vec3 centroid() const;
};

struct Scene {
  std::string path;                    // the OBJ file, for messages
  std::vector<Vec3> positions;         // OBJ `v`, as read
  std::vector<Material> materials;
  std::vector<Object> objects;
  std::vector<Patch> patches;
  std::vector<std::string> warnings;   // non-fatal problems found while loading, one line each

  Vec3 bounds_min{0.0}, bounds_max{0.0};
  // Length of the bounding box diagonal: every tolerance in space (ray offsets, minimum areas,
  // probe distances) is relative to it, so that a scene behaves the same at any scale.
  double size() const { return glm::length(bounds_max - bounds_min); }
  bool has_emitter() const;
  const Material& material_of(const Patch& p) const { return materials[p.material]; }

  // Adds a polygon (any number of corners, planar or not, convex or not) as one or more patches:
  // triangles and planar convex quads stay whole, everything else is triangulated. Degenerate
  // (zero-area) pieces are dropped with a warning. Used by the OBJ loader and by tests that build
  // scenes in code.
  void add_polygon(const std::vector<Vec3>& corners, int material, int object, int line = 0,
                   const std::vector<int>& vertex_ids = {}, const std::vector<Vec2>& uvs = {});
  int add_material(Material m);
  int add_object(std::string name);
  void update_bounds();
};

// Reads an OBJ file and its MTL libraries. Throws InputError naming file and line on malformed
// input (bad numbers, NaN/Inf coordinates, indices out of range, reflectance >= 1 or negative values)
// and NothingToBake when the scene has no emitter or no surface with area. A missing MTL file gives
// the default material (grey 0.5, no emission) and a warning.
Scene load_obj(const std::filesystem::path& path);

// The MTL files an OBJ's `mtllib` lines name, where load_obj looks for them (beside the OBJ), in order;
// throws InputError if the OBJ cannot be read.
std::vector<std::filesystem::path> material_libraries(const std::filesystem::path& obj);

}  // namespace penumbra

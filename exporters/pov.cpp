#include "exporters/pov.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "exporters/mesh.h"
#include "solver/errors.h"

namespace penumbra {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegrees = kPi / 180.0;

// POV-Ray is left-handed with y up: mirroring z keeps what the camera sees, left stays left.
// Adding 0 turns -0 into 0, so that the file reads cleanly.
Vec3 to_pov(const Vec3& p) { return {p.x, p.y, -p.z + 0.0}; }

std::string pov_vector(const Vec3& v) { return fmt::format("<{:.9g},{:.9g},{:.9g}>", v.x, v.y, v.z); }

bool is_finite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

std::string one_line(std::string text) {
  std::replace_if(text.begin(), text.end(), [](char c) { return c == '\n' || c == '\r'; }, ' ');
  return text;
}

std::string pov_string(const std::string& text) {
  std::string quoted = "\"";
  for (char c : one_line(text)) {
    if (c == '"' || c == '\\') quoted += '\\';
    quoted += c;
  }
  return quoted + "\"";
}

void check_options(const PovOptions& options) {
  if (!std::isfinite(options.exposure) || options.exposure <= 0) {
    throw OptionError(fmt::format("exposure must be a positive finite number, got {}", options.exposure));
  }
  if (options.width <= 0 || options.height <= 0) {
    throw OptionError(fmt::format("image size must be positive, got {}x{}", options.width, options.height));
  }
  if (!options.camera) return;
  const Camera& camera = *options.camera;
  if (!is_finite(camera.position) || !is_finite(camera.direction) || !is_finite(camera.up)) {
    throw OptionError("camera position, direction and up must be finite");
  }
  const double sine = glm::length(glm::cross(camera.direction, camera.up)) /
                      (glm::length(camera.direction) * glm::length(camera.up));
  if (!(sine > 1e-6)) throw OptionError("camera direction and up must be non-zero and not parallel");
  if (!(camera.vertical_fov_degrees > 0 && camera.vertical_fov_degrees < 180)) {
    throw OptionError(fmt::format("camera field of view must be in (0, 180) degrees, got {}",
                                  camera.vertical_fov_degrees));
  }
}

// Looks at the centre of the scene's bounding sphere along z, from the side that more front faces
// look towards (an open box like the Cornell box is seen through its opening; a tie takes +z, the
// front view of OBJ and Blender), far enough that the sphere fits both fields of view.
Camera automatic_camera(const Scene& scene, double aspect) {
  Vec3 lo(HUGE_VAL), hi(-HUGE_VAL);
  double area_facing_plus_z = 0, area_facing_minus_z = 0;
  for (const Patch& patch : scene.patches) {
    for (int k = 0; k < patch.corner_count; ++k) {
      lo = glm::min(lo, patch.corners[k]);
      hi = glm::max(hi, patch.corners[k]);
    }
    area_facing_plus_z += patch.area * std::max(0.0, patch.normal.z);
    area_facing_minus_z += patch.area * std::max(0.0, -patch.normal.z);
  }
  Camera camera;
  if (scene.patches.empty()) return camera;
  const Vec3 centre = 0.5 * (lo + hi);
  const double radius = std::max(0.5 * glm::length(hi - lo), 1e-9);
  const double half_vertical = 0.5 * camera.vertical_fov_degrees * kDegrees;
  const double half_horizontal = std::atan(std::tan(half_vertical) * aspect);
  const double distance = radius / std::sin(std::min(half_vertical, half_horizontal));
  const double side = area_facing_plus_z >= area_facing_minus_z ? 1.0 : -1.0;
  camera.position = centre + Vec3(0, 0, side * distance);
  camera.direction = Vec3(0, 0, -side);
  camera.up = Vec3(0, 1, 0);
  return camera;
}

// Direction length 1/(2 tan(fov/2)) over an up vector of length 1 gives the vertical field of view;
// look_at then turns direction, right and up together, keeping their lengths.
std::string camera_block(const Camera& camera, double aspect) {
  const double focal = 0.5 / std::tan(0.5 * camera.vertical_fov_degrees * kDegrees);
  const Vec3 target = camera.position + glm::normalize(camera.direction);
  return fmt::format(
      "camera {{\n  perspective\n  location {}\n  direction <0,0,{:.9g}>\n  up <0,1,0>\n"
      "  right <{:.9g},0,0>\n  sky {}\n  look_at {}\n}}\n",
      pov_vector(to_pov(camera.position)), focal, aspect, pov_vector(to_pov(glm::normalize(camera.up))),
      pov_vector(to_pov(target)));
}

void write_text(const std::filesystem::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) throw OutputError(fmt::format("cannot open {} for writing", file.string()));
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.close();
  if (!out) throw OutputError(fmt::format("failed writing {}", file.string()));
}

// One object's triangles of the conforming mesh, with its own vertex numbering.
struct ObjectTriangles {
  std::vector<int> mesh_vertex;                  // local vertex -> mesh vertex
  std::vector<std::array<int, 3>> triangles;     // local indices
};

std::vector<ObjectTriangles> split_by_object(const Scene& scene, const ConformingMesh& mesh) {
  std::vector<ObjectTriangles> parts(scene.objects.size());
  std::vector<std::map<int, int>> local_index(scene.objects.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const int patch = mesh.triangle_patch[t];
    if (patch < 0 || patch >= static_cast<int>(scene.patches.size()) ||
        scene.patches[patch].object < 0 || scene.patches[patch].object >= static_cast<int>(parts.size())) {
      throw NumericalError(fmt::format("mesh triangle {} lies on a missing patch or object", t));
    }
    const int object = scene.patches[patch].object;
    ObjectTriangles& part = parts[object];
    std::array<int, 3> local{};
    for (int k = 0; k < 3; ++k) {
      const int v = mesh.triangles[t][k];
      auto [it, inserted] = local_index[object].emplace(v, static_cast<int>(part.mesh_vertex.size()));
      if (inserted) part.mesh_vertex.push_back(v);
      local[k] = it->second;
    }
    part.triangles.push_back(local);
  }
  return parts;
}

// POV-Ray keeps mesh vertices in single precision and its per-vertex texture weights lose their
// accuracy far from the origin (bright specks on a Cornell wall at x = 550): each mesh is written
// about its own centre and translated into place.
struct CentredVertices {
  std::string block;  // vertex_vectors { ... }
  Vec3 centre;
};

CentredVertices centred_vertex_vectors(const std::vector<Vec3>& points) {
  Vec3 lo(HUGE_VAL), hi(-HUGE_VAL);
  for (const Vec3& p : points) {
    lo = glm::min(lo, to_pov(p));
    hi = glm::max(hi, to_pov(p));
  }
  CentredVertices out{fmt::format("  vertex_vectors {{ {},\n", points.size()), 0.5 * (lo + hi)};
  for (const Vec3& p : points) out.block += "    " + pov_vector(to_pov(p) - out.centre) + ",\n";
  out.block += "  }\n";
  return out;
}

// Each vertex carries its own emissive texture; face_indices name three textures per face, so
// POV-Ray interpolates the colour across the triangle.
std::string vertex_colour_objects(const Solution& solution, double exposure) {
  const Scene& scene = *solution.scene;
  const ConformingMesh& mesh = solution.mesh;
  check_mesh_values(mesh);
  std::string out;
  const std::vector<ObjectTriangles> parts = split_by_object(scene, mesh);
  for (std::size_t o = 0; o < parts.size(); ++o) {
    const ObjectTriangles& part = parts[o];
    if (part.triangles.empty()) continue;
    std::vector<Vec3> points;
    for (int v : part.mesh_vertex) points.push_back(mesh.positions[v]);
    const CentredVertices vertices = centred_vertex_vectors(points);
    out += fmt::format("// object {}: {}\nmesh2 {{\n", o, one_line(scene.objects[o].name)) + vertices.block;
    out += fmt::format("  texture_list {{ {},\n", part.mesh_vertex.size());
    for (int v : part.mesh_vertex) {
      out += fmt::format(
          "    texture {{ pigment {{ rgb {} }} finish {{ emission 1 diffuse 0 ambient 0 }} }}\n",
          pov_vector(mesh.radiosity[v] / kPi * exposure));
    }
    out += fmt::format("  }}\n  face_indices {{ {},\n", part.triangles.size());
    for (const auto& t : part.triangles) {
      out += fmt::format("    <{},{},{}>, {},{},{},\n", t[0], t[1], t[2], t[0], t[1], t[2]);
    }
    out += "  }\n  translate " + pov_vector(vertices.centre) + "\n}\n";
  }
  return out;
}

// The object's patches mapped with its lightmap; emission scales the pigment, so a texel holding
// radiosity B shows B/pi x exposure like the vertex-colour mode.
std::string lightmap_objects(const Solution& solution, const LightmapAtlas& atlas, double exposure) {
  const Scene& scene = *solution.scene;
  if (atlas.patch_uv.size() != scene.patches.size()) {
    throw NumericalError(fmt::format("lightmap atlas has uvs for {} patches, the scene has {}",
                                     atlas.patch_uv.size(), scene.patches.size()));
  }
  const double k = exposure / kPi;
  std::string out;
  for (const ObjectLightmap& lightmap : atlas.objects) {
    if (lightmap.object < 0 || lightmap.object >= static_cast<int>(scene.objects.size())) {
      throw NumericalError(fmt::format("lightmap {} names missing object {}", lightmap.file, lightmap.object));
    }
    std::vector<Vec3> vertices;
    std::vector<Vec2> uvs;
    std::vector<std::array<int, 3>> faces;
    for (std::size_t p = 0; p < scene.patches.size(); ++p) {
      const Patch& patch = scene.patches[p];
      if (patch.object != lightmap.object) continue;
      const int first = static_cast<int>(vertices.size());
      for (int c = 0; c < patch.corner_count; ++c) {
        const Vec2& uv = atlas.patch_uv[p][c];
        if (!is_finite(patch.corners[c]) || !std::isfinite(uv.x) || !std::isfinite(uv.y)) {
          throw NumericalError(fmt::format("patch {} has a non-finite corner or uv", p));
        }
        vertices.push_back(patch.corners[c]);
        uvs.push_back(uv);
      }
      // Patches are planar and convex: a fan covers them.
      for (int c = 1; c + 1 < patch.corner_count; ++c) faces.push_back({first, first + c, first + c + 1});
    }
    if (faces.empty()) continue;
    const CentredVertices centred = centred_vertex_vectors(vertices);
    out += fmt::format("// object {}: {}\nmesh2 {{\n", lightmap.object, one_line(scene.objects[lightmap.object].name)) +
           centred.block;
    out += fmt::format("  uv_vectors {{ {},\n", uvs.size());
    for (const Vec2& uv : uvs) out += fmt::format("    <{:.9g},{:.9g}>,\n", uv.x, uv.y);
    out += fmt::format("  }}\n  face_indices {{ {},\n", faces.size());
    for (const auto& f : faces) out += fmt::format("    <{},{},{}>,\n", f[0], f[1], f[2]);
    out += fmt::format("  }}\n  uv_indices {{ {},\n", faces.size());
    for (const auto& f : faces) out += fmt::format("    <{},{},{}>,\n", f[0], f[1], f[2]);
    out += fmt::format(
        "  }}\n  texture {{\n    uv_mapping pigment {{ image_map {{ exr {} interpolate 2 }} }}\n"
        "    finish {{ emission <{:.9g},{:.9g},{:.9g}> diffuse 0 ambient 0 }}\n  }}\n  translate {}\n}}\n",
        pov_string(lightmap.file), k, k, k, pov_vector(centred.centre));
  }
  return out;
}

}  // namespace

void write_pov_scene(const Solution& solution, const PovOptions& options, const LightmapAtlas* atlas,
                     const std::filesystem::path& output_dir) {
  check_options(options);
  if (solution.scene == nullptr) throw NumericalError("solution has no scene");
  const Scene& scene = *solution.scene;
  const double aspect = static_cast<double>(options.width) / options.height;
  const Camera camera = options.camera ? *options.camera : automatic_camera(scene, aspect);

  std::string include =
      "// Penumbra bake: every surface emits its baked light (radiosity / pi x exposure); there are no\n"
      "// light sources. Scene coordinates (x, y, z) appear as <x, y, -z>: POV-Ray is left-handed.\n";
  include += atlas ? lightmap_objects(solution, *atlas, options.exposure)
                   : vertex_colour_objects(solution, options.exposure);

  std::string pov = fmt::format(
      "// Penumbra bake of {}, exposure {}.\n"
      "// Render from this directory: povray +Iscene.pov +Oscene.png +W{} +H{} +A0.1 -D\n"
      "// PNG output is sRGB-encoded; for linear values write OpenEXR instead: +FE +Oscene.exr\n"
      "#version 3.7;\n"
      "global_settings {{ assumed_gamma 1.0 }}\n"
      "background {{ rgb 0 }}\n",
      one_line(scene.path.empty() ? std::string("a scene built in code") : scene.path), options.exposure,
      options.width, options.height);
  pov += camera_block(camera, aspect);
  pov += "#include \"scene.inc\"\n";

  write_text(output_dir / "scene.inc", include);
  write_text(output_dir / "scene.pov", pov);
}

}  // namespace penumbra

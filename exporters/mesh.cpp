#include "exporters/mesh.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "solver/errors.h"

// Only meshes are written: tinygltf's image codecs and external-image handling stay out.
#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>

namespace penumbra {

namespace {

void check_exposure(double exposure) {
  if (!std::isfinite(exposure) || exposure <= 0) {
    throw OptionError(fmt::format("exposure must be a positive finite number, got {}", exposure));
  }
}

const Scene& scene_of(const Solution& solution) {
  if (solution.scene == nullptr) throw NumericalError("solution has no scene");
  return *solution.scene;
}

const Patch& patch_of_triangle(const Scene& scene, const ConformingMesh& mesh, std::size_t t) {
  const int patch = mesh.triangle_patch[t];
  if (patch < 0 || patch >= static_cast<int>(scene.patches.size())) {
    throw NumericalError(fmt::format("mesh triangle {} lies on missing patch {}", t, patch));
  }
  return scene.patches[patch];
}

std::uint8_t srgb_byte(double linear) {
  const double c = std::clamp(linear, 0.0, 1.0);
  const double encoded = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
  return static_cast<std::uint8_t>(std::lround(encoded * 255.0));
}

// PLY header lines end at the newline: keep names on their line.
std::string one_line(std::string text) {
  std::replace_if(text.begin(), text.end(), [](char c) { return c == '\n' || c == '\r'; }, ' ');
  return text;
}

class LittleEndianWriter {
 public:
  void f32(double value) {
    const auto f = static_cast<float>(value);
    std::uint32_t bits;
    std::memcpy(&bits, &f, sizeof bits);
    u32(bits);
  }
  void i32(int value) { u32(static_cast<std::uint32_t>(value)); }
  void u8(std::uint8_t value) { bytes_.push_back(static_cast<char>(value)); }
  const std::string& bytes() const { return bytes_; }

 private:
  void u32(std::uint32_t bits) {
    for (int shift = 0; shift < 32; shift += 8) bytes_.push_back(static_cast<char>((bits >> shift) & 0xFF));
  }
  std::string bytes_;
};

void write_file(const std::filesystem::path& file, const std::string& header, const std::string& body) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) throw OutputError(fmt::format("cannot open {} for writing", file.string()));
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  out.write(body.data(), static_cast<std::streamsize>(body.size()));
  out.close();
  if (!out) throw OutputError(fmt::format("failed writing {}", file.string()));
}

// One object's share of the conforming mesh, grouped by material, with its own vertex numbering.
struct ObjectPart {
  std::vector<int> mesh_vertex;                        // local vertex -> mesh vertex
  std::vector<Vec3> normal;                            // per local vertex
  std::map<int, std::vector<std::uint32_t>> indices;   // material -> local triangle indices
};

std::vector<ObjectPart> split_by_object(const Scene& scene, const ConformingMesh& mesh) {
  std::vector<ObjectPart> parts(scene.objects.size());
  std::vector<std::map<int, std::uint32_t>> local_index(scene.objects.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Patch& patch = patch_of_triangle(scene, mesh, t);
    if (patch.object < 0 || patch.object >= static_cast<int>(parts.size())) {
      throw NumericalError(fmt::format("patch of mesh triangle {} has missing object {}", t, patch.object));
    }
    ObjectPart& part = parts[patch.object];
    std::vector<std::uint32_t>& indices = part.indices[patch.material];
    for (int v : mesh.triangles[t]) {
      auto [it, inserted] =
          local_index[patch.object].emplace(v, static_cast<std::uint32_t>(part.mesh_vertex.size()));
      if (inserted) {
        part.mesh_vertex.push_back(v);
        // Welded vertices lie on coplanar patches only, so the first patch's normal stands for all.
        part.normal.push_back(patch.normal);
      }
      indices.push_back(it->second);
    }
  }
  return parts;
}

// Appends raw little-endian floats or uints to the single buffer and describes them as an accessor.
class GltfBuilder {
 public:
  explicit GltfBuilder(tinygltf::Model& model) : model_(model) { model_.buffers.emplace_back(); }

  int add_vec3(const std::vector<Vec3>& values, bool with_bounds) {
    const std::size_t offset = begin_view();
    Vec3 lo(HUGE_VAL), hi(-HUGE_VAL);
    for (const Vec3& v : values) {
      append(static_cast<float>(v.x));
      append(static_cast<float>(v.y));
      append(static_cast<float>(v.z));
      lo = glm::min(lo, glm::dvec3(glm::vec3(v)));
      hi = glm::max(hi, glm::dvec3(glm::vec3(v)));
    }
    tinygltf::Accessor accessor;
    accessor.bufferView = end_view(offset, TINYGLTF_TARGET_ARRAY_BUFFER);
    accessor.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    accessor.type = TINYGLTF_TYPE_VEC3;
    accessor.count = values.size();
    if (with_bounds) {
      accessor.minValues = {lo.x, lo.y, lo.z};
      accessor.maxValues = {hi.x, hi.y, hi.z};
    }
    model_.accessors.push_back(accessor);
    return static_cast<int>(model_.accessors.size()) - 1;
  }

  int add_indices(const std::vector<std::uint32_t>& indices) {
    const std::size_t offset = begin_view();
    for (std::uint32_t index : indices) append(index);
    tinygltf::Accessor accessor;
    accessor.bufferView = end_view(offset, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    accessor.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    accessor.type = TINYGLTF_TYPE_SCALAR;
    accessor.count = indices.size();
    const auto [lo, hi] = std::minmax_element(indices.begin(), indices.end());
    accessor.minValues = {static_cast<double>(*lo)};
    accessor.maxValues = {static_cast<double>(*hi)};
    model_.accessors.push_back(accessor);
    return static_cast<int>(model_.accessors.size()) - 1;
  }

 private:
  std::size_t begin_view() const { return model_.buffers[0].data.size(); }

  int end_view(std::size_t offset, int target) {
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = offset;
    view.byteLength = model_.buffers[0].data.size() - offset;
    view.target = target;
    model_.bufferViews.push_back(view);
    return static_cast<int>(model_.bufferViews.size()) - 1;
  }

  template <typename T>
  void append(T value) {
    static_assert(sizeof(T) == 4, "glTF components written here are 4 bytes");
    std::uint32_t bits;
    std::memcpy(&bits, &value, sizeof bits);
    std::vector<unsigned char>& data = model_.buffers[0].data;
    for (int shift = 0; shift < 32; shift += 8) data.push_back(static_cast<unsigned char>((bits >> shift) & 0xFF));
  }

  tinygltf::Model& model_;
};

}  // namespace

// A NaN or Inf here is a solver bug: refuse to write a file that renderers would choke on.
void check_mesh_values(const ConformingMesh& mesh) {
  if (mesh.radiosity.size() != mesh.positions.size() ||
      mesh.triangle_patch.size() != mesh.triangles.size()) {
    throw NumericalError("conforming mesh arrays disagree in length");
  }
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    const Vec3& p = mesh.positions[v];
    const Rgb& b = mesh.radiosity[v];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      throw NumericalError(fmt::format("mesh vertex {} has a non-finite position", v));
    }
    if (!std::isfinite(b.x) || !std::isfinite(b.y) || !std::isfinite(b.z)) {
      throw NumericalError(fmt::format("mesh vertex {} has a non-finite radiosity", v));
    }
  }
  const auto vertex_count = static_cast<int>(mesh.positions.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int index : mesh.triangles[t]) {
      if (index < 0 || index >= vertex_count) {
        throw NumericalError(fmt::format("mesh triangle {} references missing vertex {}", t, index));
      }
    }
  }
}

void write_ply(const Solution& solution, const std::filesystem::path& file, double exposure) {
  check_exposure(exposure);
  const Scene& scene = scene_of(solution);
  const ConformingMesh& mesh = solution.mesh;
  check_mesh_values(mesh);

  std::string header = "ply\nformat binary_little_endian 1.0\ncomment Penumbra radiosity bake\n";
  header += fmt::format("comment radiosity_* is linear radiosity B; red/green/blue is sRGB of B x {}\n",
                        exposure);
  for (std::size_t o = 0; o < scene.objects.size(); ++o) {
    header += fmt::format("comment object {} {}\n", o, one_line(scene.objects[o].name));
  }
  header += fmt::format("element vertex {}\n", mesh.positions.size());
  header +=
      "property float x\nproperty float y\nproperty float z\n"
      "property float radiosity_r\nproperty float radiosity_g\nproperty float radiosity_b\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  header += fmt::format("element face {}\n", mesh.triangles.size());
  header += "property list uchar int vertex_indices\nend_header\n";

  LittleEndianWriter body;
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    const Vec3& p = mesh.positions[v];
    const Rgb& b = mesh.radiosity[v];
    body.f32(p.x);
    body.f32(p.y);
    body.f32(p.z);
    body.f32(b.x);
    body.f32(b.y);
    body.f32(b.z);
    body.u8(srgb_byte(b.x * exposure));
    body.u8(srgb_byte(b.y * exposure));
    body.u8(srgb_byte(b.z * exposure));
  }
  for (const auto& triangle : mesh.triangles) {
    body.u8(3);
    for (int index : triangle) body.i32(index);
  }
  write_file(file, header, body.bytes());
}

void write_gltf(const Solution& solution, const std::filesystem::path& file, double exposure) {
  check_exposure(exposure);
  const Scene& scene = scene_of(solution);
  const ConformingMesh& mesh = solution.mesh;
  check_mesh_values(mesh);

  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "Penumbra";
  GltfBuilder builder(model);
  std::map<int, int> gltf_material;  // scene material -> glTF material, for the materials in use
  tinygltf::Scene gltf_scene;

  const std::vector<ObjectPart> parts = split_by_object(scene, mesh);
  for (std::size_t o = 0; o < parts.size(); ++o) {
    const ObjectPart& part = parts[o];
    if (part.indices.empty()) continue;
    std::vector<Vec3> positions, colours;
    for (int v : part.mesh_vertex) {
      positions.push_back(mesh.positions[v]);
      colours.push_back(mesh.radiosity[v] * exposure);
    }
    const int position_accessor = builder.add_vec3(positions, true);
    const int normal_accessor = builder.add_vec3(part.normal, false);
    const int colour_accessor = builder.add_vec3(colours, false);

    tinygltf::Mesh gltf_mesh;
    gltf_mesh.name = scene.objects[o].name;
    for (const auto& [material, indices] : part.indices) {
      auto [it, inserted] = gltf_material.emplace(material, static_cast<int>(model.materials.size()));
      if (inserted) {
        const Material& m = scene.materials.at(material);
        tinygltf::Material gltf_mat;
        gltf_mat.name = m.name;
        gltf_mat.pbrMetallicRoughness.baseColorFactor = {m.reflectance.x, m.reflectance.y,
                                                         m.reflectance.z, 1.0};
        gltf_mat.pbrMetallicRoughness.metallicFactor = 0.0;
        gltf_mat.pbrMetallicRoughness.roughnessFactor = 1.0;
        model.materials.push_back(gltf_mat);
      }
      tinygltf::Primitive primitive;
      primitive.attributes["POSITION"] = position_accessor;
      primitive.attributes["NORMAL"] = normal_accessor;
      primitive.attributes["COLOR_0"] = colour_accessor;
      primitive.indices = builder.add_indices(indices);
      primitive.material = it->second;
      primitive.mode = TINYGLTF_MODE_TRIANGLES;
      gltf_mesh.primitives.push_back(primitive);
    }
    model.meshes.push_back(gltf_mesh);

    tinygltf::Node node;
    node.name = scene.objects[o].name;
    node.mesh = static_cast<int>(model.meshes.size()) - 1;
    model.nodes.push_back(node);
    gltf_scene.nodes.push_back(static_cast<int>(model.nodes.size()) - 1);
  }
  // glTF forbids empty buffers: a scene without triangles is a file with nodes and no data.
  if (model.buffers[0].data.empty()) model.buffers.clear();
  model.scenes.push_back(gltf_scene);
  model.defaultScene = 0;

  tinygltf::TinyGLTF writer;
  const bool embed_images = false, embed_buffers = true, pretty_print = true, binary = false;
  if (!writer.WriteGltfSceneToFile(&model, file.string(), embed_images, embed_buffers, pretty_print,
                                   binary)) {
    throw OutputError(fmt::format("cannot write {}", file.string()));
  }
}

}  // namespace penumbra

// The vertex-colour meshes read back by independent readers: a PLY parser written here from the
// format's specification, tinygltf's loader, and Blender's own importers (Blender must be on PATH).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "exporters/mesh.h"
#include "solver/errors.h"

#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>

namespace penumbra {
namespace {

namespace fs = std::filesystem;

Patch make_patch(const std::vector<Vec3>& corners, const Vec3& normal, double area, int material,
                 int object) {
  Patch patch;
  patch.corner_count = static_cast<int>(corners.size());
  for (std::size_t k = 0; k < corners.size(); ++k) patch.corners[k] = corners[k];
  patch.normal = normal;
  patch.area = area;
  patch.material = material;
  patch.object = object;
  return patch;
}

// Two objects of different materials: a unit floor quad (y = 0, facing +y) split into two
// triangles, and a wall triangle (z = -1, facing +z). Every vertex has its own radiosity.
struct TwoObjectScene {
  Scene scene;
  Solution solution;

  TwoObjectScene() {
    scene.path = "two_objects.obj";
    Material white;
    white.name = "white";
    white.reflectance = Rgb(0.8, 0.7, 0.6);
    Material red;
    red.name = "red";
    red.reflectance = Rgb(0.6, 0.1, 0.05);
    scene.materials = {white, red};
    scene.objects = {Object{"Floor"}, Object{"Wall"}};
    scene.patches.push_back(make_patch({{0, 0, 0}, {1, 0, 0}, {1, 0, -1}, {0, 0, -1}}, {0, 1, 0}, 1, 0, 0));
    scene.patches.push_back(make_patch({{0, 0, -1}, {1, 0, -1}, {0, 1, -1}}, {0, 0, 1}, 0.5, 1, 1));
    scene.bounds_min = Vec3(0, 0, -1);
    scene.bounds_max = Vec3(1, 1, 0);

    ConformingMesh& mesh = solution.mesh;
    mesh.positions = {{0, 0, 0}, {1, 0, 0}, {1, 0, -1}, {0, 0, -1}, {0, 0, -1}, {1, 0, -1}, {0, 1, -1}};
    // With exposure 2 these display as linear 0, 0.5, 1, 0.18 (mid grey), 6 (clamped), 0.0031308.
    mesh.radiosity = {{0.0, 0.25, 0.5},  {0.25, 0.5, 0.09},    {0.5, 0.0, 3.0},   {0.107, 0.107, 0.107},
                      {3.0, 0.25, 0.0},  {0.0015654, 0.5, 0.25}, {0.125, 0.125, 0.125}};
    mesh.vertex_patch = {0, 0, 0, 0, 1, 1, 1};
    mesh.triangles = {{0, 1, 2}, {0, 2, 3}, {4, 5, 6}};
    mesh.triangle_patch = {0, 0, 1};
    mesh.patch_triangle_begin = {0, 2, 3};

    solution.scene = &scene;
    for (int p = 0; p < 2; ++p) {
      Leaf leaf;
      leaf.patch = p;
      leaf.corner_count = scene.patches[p].corner_count;
      leaf.corners = scene.patches[p].corners;
      leaf.area = scene.patches[p].area;
      leaf.radiosity = Rgb(0.2);
      solution.leaves.push_back(leaf);
    }
    solution.patch_leaf_begin = {0, 1, 2};
  }
};

fs::path fresh_directory(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                        ("penumbra_mesh_export_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// The sRGB transfer function (IEC 61966-2-1), quantised as 8-bit colour is.
int srgb_byte(double linear) {
  const double c = std::min(std::max(linear, 0.0), 1.0);
  const double encoded = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1 / 2.4) - 0.055;
  return static_cast<int>(std::lround(255 * encoded));
}

struct PlyFile {
  std::vector<std::string> header;
  std::vector<std::array<float, 6>> vertex_floats;
  std::vector<std::array<int, 3>> vertex_colours;
  std::vector<std::vector<int>> faces;
};

// Reads exactly the layout the exporter promises; any other layout fails the test.
PlyFile read_ply(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  PlyFile ply;
  std::string line;
  std::size_t vertex_count = 0, face_count = 0;
  while (std::getline(in, line) && line != "end_header") {
    ply.header.push_back(line);
    std::istringstream words(line);
    std::string keyword, element;
    words >> keyword >> element;
    if (keyword == "element" && element == "vertex") words >> vertex_count;
    if (keyword == "element" && element == "face") words >> face_count;
  }
  auto read_u32 = [&in]() {
    unsigned char b[4];
    in.read(reinterpret_cast<char*>(b), 4);
    return static_cast<std::uint32_t>(b[0]) | (static_cast<std::uint32_t>(b[1]) << 8) |
           (static_cast<std::uint32_t>(b[2]) << 16) | (static_cast<std::uint32_t>(b[3]) << 24);
  };
  for (std::size_t v = 0; v < vertex_count; ++v) {
    std::array<float, 6> floats{};
    for (float& f : floats) {
      const std::uint32_t bits = read_u32();
      std::memcpy(&f, &bits, 4);
    }
    std::array<int, 3> colour{};
    for (int& c : colour) c = in.get();
    ply.vertex_floats.push_back(floats);
    ply.vertex_colours.push_back(colour);
  }
  for (std::size_t f = 0; f < face_count; ++f) {
    std::vector<int> face(static_cast<std::size_t>(in.get()));
    for (int& index : face) index = static_cast<int>(read_u32());
    ply.faces.push_back(face);
  }
  EXPECT_TRUE(in.good()) << "PLY body shorter than its header says";
  in.get();
  EXPECT_TRUE(in.eof()) << "PLY body longer than its header says";
  return ply;
}

bool blender_installed() { return std::system("which blender > /dev/null 2>&1") == 0; }

// Runs a Python script in headless Blender; returns its stdout (the script prints its findings).
std::string run_blender(const fs::path& dir, const std::string& script) {
  const fs::path script_file = dir / "check.py";
  std::ofstream(script_file) << script;
  const fs::path output = dir / "blender.out";
  const std::string command = "blender -b --factory-startup -noaudio --python " + script_file.string() +
                              " > " + output.string() + " 2>&1";
  EXPECT_EQ(std::system(command.c_str()), 0) << "blender failed; see " << output;
  std::ifstream in(output);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(PlyExport, HeaderDeclaresTheDocumentedLayout) {
  TwoObjectScene fixture;
  const fs::path file = fresh_directory("ply_header") / "scene.ply";
  write_ply(fixture.solution, file, 2);
  const PlyFile ply = read_ply(file);
  ASSERT_GE(ply.header.size(), 2u);
  EXPECT_EQ(ply.header[0], "ply");
  EXPECT_EQ(ply.header[1], "format binary_little_endian 1.0");
  std::vector<std::string> declarations;
  bool names_floor = false, names_wall = false;
  for (const std::string& line : ply.header) {
    if (line.rfind("comment", 0) == 0) {
      names_floor |= line.find("Floor") != std::string::npos;
      names_wall |= line.find("Wall") != std::string::npos;
    } else if (line.rfind("element", 0) == 0 || line.rfind("property", 0) == 0) {
      declarations.push_back(line);
    }
  }
  const std::vector<std::string> expected = {
      "element vertex 7",         "property float x",          "property float y",
      "property float z",         "property float radiosity_r", "property float radiosity_g",
      "property float radiosity_b", "property uchar red",      "property uchar green",
      "property uchar blue",      "element face 3",            "property list uchar int vertex_indices"};
  EXPECT_EQ(declarations, expected);
  EXPECT_TRUE(names_floor && names_wall) << "object names belong in a comment";
}

TEST(PlyExport, VerticesCarryLinearRadiosityAndSrgbDisplayColour) {
  TwoObjectScene fixture;
  const double exposure = 2;
  const fs::path file = fresh_directory("ply_values") / "scene.ply";
  write_ply(fixture.solution, file, exposure);
  const PlyFile ply = read_ply(file);
  const ConformingMesh& mesh = fixture.solution.mesh;
  ASSERT_EQ(ply.vertex_floats.size(), mesh.positions.size());
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(ply.vertex_floats[v][c], static_cast<float>(mesh.positions[v][c])) << "vertex " << v;
      EXPECT_EQ(ply.vertex_floats[v][3 + c], static_cast<float>(mesh.radiosity[v][c])) << "vertex " << v;
      EXPECT_EQ(ply.vertex_colours[v][c], srgb_byte(mesh.radiosity[v][c] * exposure)) << "vertex " << v;
    }
  }
  // Known points of the sRGB curve: linear 0.5 is 188, 18% mid grey is 118.
  EXPECT_EQ(ply.vertex_colours[0][0], 0);
  EXPECT_EQ(ply.vertex_colours[0][1], 188);
  EXPECT_EQ(ply.vertex_colours[0][2], 255);
  EXPECT_EQ(ply.vertex_colours[1][2], 118);
  EXPECT_EQ(ply.vertex_colours[2][2], 255) << "display colour above 1 is clamped";
}

TEST(PlyExport, FacesAreTheMeshTriangles) {
  TwoObjectScene fixture;
  const fs::path file = fresh_directory("ply_faces") / "scene.ply";
  write_ply(fixture.solution, file);
  const PlyFile ply = read_ply(file);
  ASSERT_EQ(ply.faces.size(), fixture.solution.mesh.triangles.size());
  for (std::size_t t = 0; t < ply.faces.size(); ++t) {
    const auto& triangle = fixture.solution.mesh.triangles[t];
    EXPECT_EQ(ply.faces[t], std::vector<int>(triangle.begin(), triangle.end()));
  }
}

TEST(PlyExport, BlenderImportsIt) {
  if (!blender_installed()) FAIL() << "blender is not on PATH: the Blender import cannot be checked";
  TwoObjectScene fixture;
  const fs::path dir = fresh_directory("ply_blender");
  write_ply(fixture.solution, dir / "scene.ply");
  const std::string out = run_blender(dir, R"(
import bpy, sys
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_mesh.ply(filepath=")" + (dir / "scene.ply").string() + R"(")
meshes = [o for o in bpy.context.scene.objects if o.type == 'MESH']
mesh = meshes[0].data
print("RESULT objects=%d vertices=%d faces=%d colours=%d" % (len(meshes), len(mesh.vertices),
      len(mesh.polygons), len(mesh.color_attributes)))
sys.stdout.flush()
)");
  // Blender's importer drops nothing here: all 7 vertices are referenced by a face.
  EXPECT_NE(out.find("RESULT objects=1 vertices=7 faces=3 colours=1"), std::string::npos) << out;
}

const tinygltf::Node* node_named(const tinygltf::Model& model, const std::string& name) {
  for (const tinygltf::Node& node : model.nodes) {
    if (node.name == name) return &node;
  }
  return nullptr;
}

// Float VEC3 (or uint SCALAR) values of an accessor, from its tightly packed buffer view.
std::vector<float> accessor_floats(const tinygltf::Model& model, int index) {
  const tinygltf::Accessor& accessor = model.accessors.at(index);
  EXPECT_EQ(accessor.componentType, TINYGLTF_COMPONENT_TYPE_FLOAT);
  EXPECT_EQ(accessor.type, TINYGLTF_TYPE_VEC3);
  const tinygltf::BufferView& view = model.bufferViews.at(accessor.bufferView);
  const unsigned char* data = model.buffers.at(view.buffer).data.data() + view.byteOffset + accessor.byteOffset;
  std::vector<float> values(accessor.count * 3);
  std::memcpy(values.data(), data, values.size() * sizeof(float));
  return values;
}

std::vector<std::uint32_t> accessor_indices(const tinygltf::Model& model, int index) {
  const tinygltf::Accessor& accessor = model.accessors.at(index);
  EXPECT_EQ(accessor.componentType, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT);
  const tinygltf::BufferView& view = model.bufferViews.at(accessor.bufferView);
  const unsigned char* data = model.buffers.at(view.buffer).data.data() + view.byteOffset + accessor.byteOffset;
  std::vector<std::uint32_t> values(accessor.count);
  std::memcpy(values.data(), data, values.size() * sizeof(std::uint32_t));
  return values;
}

tinygltf::Model load_gltf(const fs::path& file) {
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string error, warning;
  EXPECT_TRUE(loader.LoadASCIIFromFile(&model, &error, &warning, file.string())) << error;
  EXPECT_TRUE(error.empty()) << error;
  EXPECT_TRUE(warning.empty()) << warning;
  return model;
}

TEST(GltfExport, OneNamedMeshNodeAndMaterialPerObject) {
  TwoObjectScene fixture;
  const fs::path file = fresh_directory("gltf_names") / "scene.gltf";
  write_gltf(fixture.solution, file);
  const tinygltf::Model model = load_gltf(file);
  EXPECT_EQ(model.asset.version, "2.0");
  ASSERT_EQ(model.meshes.size(), 2u);
  ASSERT_EQ(model.nodes.size(), 2u);
  ASSERT_EQ(model.scenes.size(), 1u);
  EXPECT_EQ(model.scenes[0].nodes.size(), 2u);
  for (const auto& [object, material, kd] :
       {std::tuple{"Floor", "white", Rgb(0.8, 0.7, 0.6)}, std::tuple{"Wall", "red", Rgb(0.6, 0.1, 0.05)}}) {
    const tinygltf::Node* node = node_named(model, object);
    ASSERT_NE(node, nullptr) << object;
    const tinygltf::Mesh& mesh = model.meshes.at(node->mesh);
    EXPECT_EQ(mesh.name, object);
    ASSERT_EQ(mesh.primitives.size(), 1u);
    const tinygltf::Material& gltf_material = model.materials.at(mesh.primitives[0].material);
    EXPECT_EQ(gltf_material.name, material);
    const std::vector<double> base_colour = {kd.x, kd.y, kd.z, 1.0};
    EXPECT_EQ(gltf_material.pbrMetallicRoughness.baseColorFactor, base_colour);
  }
}

// Each glTF triangle, looked up through its indices, must be a mesh triangle of that object, with
// the mesh's positions, its radiosity x exposure as COLOR_0 and its patch's normal.
TEST(GltfExport, AttributesReproduceTheMesh) {
  TwoObjectScene fixture;
  const double exposure = 0.5;
  const fs::path file = fresh_directory("gltf_values") / "scene.gltf";
  write_gltf(fixture.solution, file, exposure);
  const tinygltf::Model model = load_gltf(file);
  const ConformingMesh& mesh = fixture.solution.mesh;
  const std::vector<std::vector<int>> object_triangles = {{0, 1}, {2}};
  for (int object = 0; object < 2; ++object) {
    const tinygltf::Node* node = node_named(model, fixture.scene.objects[object].name);
    ASSERT_NE(node, nullptr);
    const tinygltf::Primitive& primitive = model.meshes.at(node->mesh).primitives.at(0);
    EXPECT_EQ(primitive.mode, TINYGLTF_MODE_TRIANGLES);
    ASSERT_EQ(primitive.attributes.count("POSITION"), 1u);
    ASSERT_EQ(primitive.attributes.count("NORMAL"), 1u);
    ASSERT_EQ(primitive.attributes.count("COLOR_0"), 1u);
    const std::vector<float> positions = accessor_floats(model, primitive.attributes.at("POSITION"));
    const std::vector<float> normals = accessor_floats(model, primitive.attributes.at("NORMAL"));
    const std::vector<float> colours = accessor_floats(model, primitive.attributes.at("COLOR_0"));
    const std::vector<std::uint32_t> indices = accessor_indices(model, primitive.indices);
    ASSERT_EQ(indices.size(), 3 * object_triangles[object].size());
    const Vec3 normal = fixture.scene.patches[object].normal;
    for (std::size_t t = 0; t < object_triangles[object].size(); ++t) {
      const auto& triangle = mesh.triangles[object_triangles[object][t]];
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t local = indices[3 * t + k];
        ASSERT_LT(3 * local + 2, positions.size());
        for (int c = 0; c < 3; ++c) {
          EXPECT_EQ(positions[3 * local + c], static_cast<float>(mesh.positions[triangle[k]][c]));
          EXPECT_EQ(colours[3 * local + c], static_cast<float>(mesh.radiosity[triangle[k]][c] * exposure));
          EXPECT_EQ(normals[3 * local + c], static_cast<float>(normal[c]));
        }
      }
    }
    // glTF requires POSITION bounds: the object's box.
    const tinygltf::Accessor& position_accessor = model.accessors.at(primitive.attributes.at("POSITION"));
    const std::vector<double> expected_min = {0, 0, -1};
    const std::vector<double> expected_max = object == 0 ? std::vector<double>{1, 0, 0}
                                                         : std::vector<double>{1, 1, -1};
    EXPECT_EQ(position_accessor.minValues, expected_min);
    EXPECT_EQ(position_accessor.maxValues, expected_max);
  }
}

// Blender 3.4's default import_shading='NORMALS' uses np.bool, which Debian's NumPy 1.24 no longer
// has; flat shading skips that code and suits baked light, which needs no shading normals.
TEST(GltfExport, BlenderImportsObjectsWithVertexColours) {
  if (!blender_installed()) FAIL() << "blender is not on PATH: the Blender import cannot be checked";
  TwoObjectScene fixture;
  const fs::path dir = fresh_directory("gltf_blender");
  write_gltf(fixture.solution, dir / "scene.gltf");
  const std::string out = run_blender(dir, R"(
import bpy, sys
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=")" + (dir / "scene.gltf").string() + R"(", import_shading='FLAT')
for name in ("Floor", "Wall"):
    obj = bpy.data.objects.get(name)
    if obj is None:
        print("RESULT %s missing" % name)
        continue
    mesh = obj.data
    print("RESULT %s vertices=%d faces=%d colours=%d material=%s" % (name, len(mesh.vertices),
          len(mesh.polygons), len(mesh.color_attributes), mesh.materials[0].name))
sys.stdout.flush()
)");
  EXPECT_NE(out.find("RESULT Floor vertices=4 faces=2 colours=1 material=white"), std::string::npos) << out;
  EXPECT_NE(out.find("RESULT Wall vertices=3 faces=1 colours=1 material=red"), std::string::npos) << out;
}

TEST(MeshExport, RefusesNonFiniteValues) {
  const fs::path dir = fresh_directory("non_finite");
  {
    TwoObjectScene fixture;
    fixture.solution.mesh.radiosity[3].y = std::numeric_limits<double>::quiet_NaN();
    EXPECT_THROW(write_ply(fixture.solution, dir / "a.ply"), NumericalError);
    EXPECT_THROW(write_gltf(fixture.solution, dir / "a.gltf"), NumericalError);
  }
  {
    TwoObjectScene fixture;
    fixture.solution.mesh.positions[5].z = std::numeric_limits<double>::infinity();
    EXPECT_THROW(write_ply(fixture.solution, dir / "b.ply"), NumericalError);
    EXPECT_THROW(write_gltf(fixture.solution, dir / "b.gltf"), NumericalError);
  }
  EXPECT_TRUE(fs::is_empty(dir)) << "nothing is written when a value is refused";
}

TEST(MeshExport, UnwritablePathIsAnOutputError) {
  TwoObjectScene fixture;
  const fs::path missing = fresh_directory("unwritable") / "no_such_dir";
  EXPECT_THROW(write_ply(fixture.solution, missing / "scene.ply"), OutputError);
  EXPECT_THROW(write_gltf(fixture.solution, missing / "scene.gltf"), OutputError);
}

TEST(MeshExport, ExposureMustBePositive) {
  TwoObjectScene fixture;
  const fs::path dir = fresh_directory("exposure");
  EXPECT_THROW(write_ply(fixture.solution, dir / "scene.ply", 0), OptionError);
  EXPECT_THROW(write_gltf(fixture.solution, dir / "scene.gltf", -1), OptionError);
}

}  // namespace
}  // namespace penumbra

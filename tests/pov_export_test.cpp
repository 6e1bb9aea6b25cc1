// The POV-Ray scene rendered by the real POV-Ray 3.7 into linear OpenEXR: displayed values must be
// radiosity / pi x exposure, interpolated across triangles, in the right place on the image.
#include <gtest/gtest.h>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imageio.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include <unistd.h>

#include "exporters/pov.h"
#include "solver/errors.h"

namespace penumbra {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = 3.14159265358979323846;

fs::path fresh_directory(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                        ("penumbra_pov_export_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// A quad facing +z (corners counter-clockwise seen from +z) as one object with one leaf.
void add_quad(Scene& scene, Solution& solution, const std::string& name, double x0, double x1, double y0,
              double y1, double z, const std::array<Rgb, 4>& corner_radiosity) {
  const int object = static_cast<int>(scene.objects.size());
  scene.objects.push_back(Object{name});
  Patch patch;
  patch.corner_count = 4;
  patch.corners = {Vec3(x0, y0, z), Vec3(x1, y0, z), Vec3(x1, y1, z), Vec3(x0, y1, z)};
  patch.normal = Vec3(0, 0, 1);
  patch.area = (x1 - x0) * (y1 - y0);
  patch.material = 0;
  patch.object = object;
  const int patch_index = static_cast<int>(scene.patches.size());
  scene.patches.push_back(patch);

  Leaf leaf;
  leaf.patch = patch_index;
  leaf.corner_count = 4;
  leaf.corners = patch.corners;
  leaf.area = patch.area;
  leaf.radiosity = 0.25 * (corner_radiosity[0] + corner_radiosity[1] + corner_radiosity[2] + corner_radiosity[3]);
  if (solution.patch_leaf_begin.empty()) solution.patch_leaf_begin.push_back(0);
  solution.leaves.push_back(leaf);
  solution.patch_leaf_begin.push_back(solution.leaves.size());

  ConformingMesh& mesh = solution.mesh;
  const int first = static_cast<int>(mesh.positions.size());
  if (mesh.patch_triangle_begin.empty()) mesh.patch_triangle_begin.push_back(0);
  for (int k = 0; k < 4; ++k) {
    mesh.positions.push_back(patch.corners[k]);
    mesh.radiosity.push_back(corner_radiosity[k]);
    mesh.vertex_patch.push_back(patch_index);
  }
  mesh.triangles.push_back({first, first + 1, first + 2});
  mesh.triangles.push_back({first, first + 2, first + 3});
  mesh.triangle_patch.insert(mesh.triangle_patch.end(), {patch_index, patch_index});
  mesh.patch_triangle_begin.push_back(mesh.triangles.size());
}

struct Bake {
  Scene scene;
  Solution solution;
  Bake() {
    scene.path = "in code";
    scene.materials.push_back(Material{"grey", Rgb(0.5), Rgb(0.0), 0});
    solution.scene = &scene;
  }
};

Camera camera_on_z_axis(double distance, double vertical_fov_degrees) {
  Camera camera;
  camera.position = Vec3(0, 0, distance);
  camera.direction = Vec3(0, 0, -1);
  camera.up = Vec3(0, 1, 0);
  camera.vertical_fov_degrees = vertical_fov_degrees;
  return camera;
}

struct Image {
  int width = 0, height = 0;
  std::vector<float> rgb;  // rows from the top
  Rgb at(int column, int row) const {
    const std::size_t i = 3 * (static_cast<std::size_t>(row) * width + column);
    return Rgb(rgb[i], rgb[i + 1], rgb[i + 2]);
  }
};

// POV-Ray writes OpenEXR linearly (no gamma): the values are the scene's radiance as displayed.
Image render(const fs::path& dir, int width, int height) {
  const std::string command = "cd '" + dir.string() + "' && povray +Iscene.pov +Orender.exr +FE +W" +
                              std::to_string(width) + " +H" + std::to_string(height) +
                              " -D -A -GA > povray.log 2>&1";
  EXPECT_EQ(std::system(command.c_str()), 0) << "povray failed; see " << dir / "povray.log";
  Image image;
  OIIO::ImageBuf buffer((dir / "render.exr").string());
  if (!buffer.read(0, 0, true, OIIO::TypeDesc::FLOAT)) {
    ADD_FAILURE() << "cannot read the render: " << buffer.geterror();
    return image;
  }
  image.width = buffer.spec().width;
  image.height = buffer.spec().height;
  image.rgb.resize(static_cast<std::size_t>(image.width) * image.height * 3);
  buffer.get_pixels(OIIO::ROI(0, image.width, 0, image.height, 0, 1, 0, 3), OIIO::TypeDesc::FLOAT,
                    image.rgb.data());
  return image;
}

void expect_near_relative(const Rgb& actual, const Rgb& expected, double tolerance, const std::string& where) {
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(actual[c], expected[c], tolerance * expected[c]) << where << ", channel " << c;
  }
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

class PovExport : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(std::system("which povray > /dev/null 2>&1"), 0)
        << "povray is not installed (the install script installs Debian's povray)";
  }
};

TEST_F(PovExport, SceneHasNoLightSourcesAndIncludesItsObjects) {
  Bake bake;
  add_quad(bake.scene, bake.solution, "Panel", -1, 1, -1, 1, 0, {Rgb(1), Rgb(1), Rgb(1), Rgb(1)});
  const fs::path dir = fresh_directory("text");
  write_pov_scene(bake.solution, PovOptions{}, nullptr, dir);
  const std::string pov = read_text(dir / "scene.pov");
  const std::string include = read_text(dir / "scene.inc");
  EXPECT_NE(pov.find("#include \"scene.inc\""), std::string::npos);
  EXPECT_NE(pov.find("assumed_gamma 1.0"), std::string::npos);
  EXPECT_NE(pov.find("povray +Iscene.pov"), std::string::npos) << "the render command is stated";
  EXPECT_EQ((pov + include).find("light_source"), std::string::npos);
  EXPECT_NE(include.find("Panel"), std::string::npos);
}

TEST_F(PovExport, UniformRadiosityShowsRadianceTimesExposure) {
  Bake bake;
  const Rgb b(1.5, 1.5, 1.5);
  add_quad(bake.scene, bake.solution, "Panel", -10, 10, -10, 10, 0, {b, b, b, b});
  PovOptions options;
  options.camera = camera_on_z_axis(5, 40);
  options.exposure = 1.3;
  const fs::path dir = fresh_directory("uniform");
  write_pov_scene(bake.solution, options, nullptr, dir);
  const Image image = render(dir, 64, 64);
  ASSERT_EQ(image.width, 64);
  expect_near_relative(image.at(32, 32), b / kPi * options.exposure, 0.02, "centre pixel");
}

// Without a camera the view is framed around the bounding sphere from the +z side (the side the
// quad faces): the quad is seen whole, so the image corners, outside its circumscribed circle, are
// background.
TEST_F(PovExport, AutomaticCameraFramesTheScene) {
  Bake bake;
  const Rgb b(2.0, 1.0, 0.5);
  add_quad(bake.scene, bake.solution, "Panel", 3, 5, -2, 0, -7, {b, b, b, b});
  const fs::path dir = fresh_directory("framing");
  write_pov_scene(bake.solution, PovOptions{}, nullptr, dir);
  const Image image = render(dir, 64, 48);
  ASSERT_EQ(image.width, 64);
  expect_near_relative(image.at(32, 24), b / kPi, 0.02, "centre pixel");
  for (const auto& [column, row] : {std::pair{0, 0}, {63, 0}, {0, 47}, {63, 47}}) {
    EXPECT_EQ(image.at(column, row), Rgb(0.0)) << "corner " << column << "," << row;
  }
}

// B runs linearly from 0.5 at x = -1 to 2.5 at x = 1 over a quad that exactly fills the view
// (distance 2, half-height 1: vertical field of view 2 atan(1/2)). POV-Ray interpolates the vertex
// textures across each triangle, so the pixel whose centre sees x shows (1.5 + x)/pi x exposure.
TEST_F(PovExport, VertexColoursInterpolateAcrossTriangles) {
  Bake bake;
  const Rgb left(0.5, 0.5, 0.5), right(2.5, 2.5, 2.5);
  add_quad(bake.scene, bake.solution, "Ramp", -1, 1, -1, 1, 0, {left, right, right, left});
  PovOptions options;
  options.camera = camera_on_z_axis(2, 2 * std::atan(0.5) * 180 / kPi);
  options.exposure = 0.8;
  const fs::path dir = fresh_directory("ramp");
  write_pov_scene(bake.solution, options, nullptr, dir);
  const int size = 64;
  const Image image = render(dir, size, size);
  ASSERT_EQ(image.width, size);
  for (int column : {size / 4, 3 * size / 4}) {
    const double x = 2.0 * (column + 0.5) / size - 1;
    for (int row : {size / 4, size / 2, 3 * size / 4}) {
      expect_near_relative(image.at(column, row), Rgb(1.5 + x) / kPi * options.exposure, 0.02,
                           "column " + std::to_string(column) + " row " + std::to_string(row));
    }
  }
}

// In the scene's right-handed frame a viewer at +z looking toward -z with y up has +x on the right
// (x cross y = z points back at the viewer) and +y at the top. POV-Ray is left-handed; writing
// (x, y, -z) for points and camera alike must keep both: a mirrored image would put +x on the left.
TEST_F(PovExport, FrameConversionKeepsRightAndUp) {
  Bake bake;
  const Rgb b(3.0, 3.0, 3.0);
  add_quad(bake.scene, bake.solution, "RightUpper", 0.5, 1.5, 0.5, 1.5, 0, {b, b, b, b});
  PovOptions options;
  options.camera = camera_on_z_axis(6, 40);
  const fs::path dir = fresh_directory("frame");
  write_pov_scene(bake.solution, options, nullptr, dir);
  const Image image = render(dir, 64, 64);
  ASSERT_EQ(image.width, 64);
  double lit_right = 0, lit_left = 0, lit_top = 0, lit_bottom = 0;
  for (int row = 0; row < image.height; ++row) {
    for (int column = 0; column < image.width; ++column) {
      const double value = image.at(column, row).x;
      (column < image.width / 2 ? lit_left : lit_right) += value;
      (row < image.height / 2 ? lit_top : lit_bottom) += value;
    }
  }
  EXPECT_GT(lit_right, 0);
  EXPECT_EQ(lit_left, 0) << "an object at +x must not show on the left";
  EXPECT_GT(lit_top, 0);
  EXPECT_EQ(lit_bottom, 0) << "an object at +y must not show at the bottom";
}

// An 8x8 lightmap, top half (rows 0-3 of the file) radiosity 2, bottom half 0.5, its right half with
// green halved, mapped with uv (0,0) at the bottom-left texel corner (v up, as in OBJ and POV-Ray)
// onto a quad that fills the view. Away from the half boundaries bilinear filtering changes nothing,
// so a quarter of the way in from each side the image shows texel radiosity / pi x exposure.
TEST_F(PovExport, LightmapModeShowsTexelsAtTheirUv) {
  Bake bake;
  const Rgb unused(1.0);
  add_quad(bake.scene, bake.solution, "Panel", -1, 1, -1, 1, 0, {unused, unused, unused, unused});
  const fs::path dir = fresh_directory("lightmap");
  fs::create_directories(dir / "lightmaps");
  const int texels = 8;
  std::vector<float> lightmap(texels * texels * 3);
  for (int row = 0; row < texels; ++row) {
    for (int column = 0; column < texels; ++column) {
      const float value = row < texels / 2 ? 2.0f : 0.5f;
      float* texel = &lightmap[3 * (row * texels + column)];
      texel[0] = value;
      texel[1] = column < texels / 2 ? value : value / 2;
      texel[2] = value;
    }
  }
  const std::string exr = (dir / "lightmaps" / "Panel.exr").string();
  auto out = OIIO::ImageOutput::create(exr);
  ASSERT_TRUE(out);
  ASSERT_TRUE(out->open(exr, OIIO::ImageSpec(texels, texels, 3, OIIO::TypeDesc::FLOAT)));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, lightmap.data()));
  ASSERT_TRUE(out->close());

  LightmapAtlas atlas;
  atlas.patch_uv = {{Vec2(0, 0), Vec2(1, 0), Vec2(1, 1), Vec2(0, 1)}};
  atlas.objects = {ObjectLightmap{0, "lightmaps/Panel.exr", texels, texels, false}};
  PovOptions options;
  options.camera = camera_on_z_axis(2, 2 * std::atan(0.5) * 180 / kPi);
  options.exposure = 1.7;
  write_pov_scene(bake.solution, options, &atlas, dir);
  const int size = 64;
  const Image image = render(dir, size, size);
  ASSERT_EQ(image.width, size);
  const double k = options.exposure / kPi;
  expect_near_relative(image.at(size / 4, size / 4), Rgb(2.0, 2.0, 2.0) * k, 0.02, "top left");
  expect_near_relative(image.at(3 * size / 4, size / 4), Rgb(2.0, 1.0, 2.0) * k, 0.02, "top right");
  expect_near_relative(image.at(size / 4, 3 * size / 4), Rgb(0.5, 0.5, 0.5) * k, 0.02, "bottom left");
  expect_near_relative(image.at(3 * size / 4, 3 * size / 4), Rgb(0.5, 0.25, 0.5) * k, 0.02, "bottom right");
}

TEST_F(PovExport, RefusesNonFiniteValuesAndBadOptions) {
  Bake bake;
  add_quad(bake.scene, bake.solution, "Panel", -1, 1, -1, 1, 0, {Rgb(1), Rgb(1), Rgb(1), Rgb(1)});
  const fs::path dir = fresh_directory("refusals");
  PovOptions bad_exposure;
  bad_exposure.exposure = 0;
  EXPECT_THROW(write_pov_scene(bake.solution, bad_exposure, nullptr, dir), OptionError);
  PovOptions bad_camera;
  bad_camera.camera = Camera{Vec3(0, 0, 5), Vec3(0, 1, 0), Vec3(0, 1, 0), 40};
  EXPECT_THROW(write_pov_scene(bake.solution, bad_camera, nullptr, dir), OptionError);
  EXPECT_THROW(write_pov_scene(bake.solution, PovOptions{}, nullptr, dir / "missing"), OutputError);
  bake.solution.mesh.radiosity[2].z = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(write_pov_scene(bake.solution, PovOptions{}, nullptr, dir), NumericalError);
  EXPECT_TRUE(fs::is_empty(dir)) << "nothing is written when the input is refused";
}

}  // namespace
}  // namespace penumbra

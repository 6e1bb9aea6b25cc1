// Lightmap atlases and EXRs, checked against a known smooth radiosity field: a hand-made conforming
// mesh whose vertex radiosity is a linear function of position, so the reconstruction, its box
// filter and its bilinear lookups are all known exactly.
#include "exporters/lightmap.h"

#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "solver/errors.h"

namespace penumbra {
namespace {

namespace fs = std::filesystem;

// Positive everywhere the scenes below reach, a different linear function per channel.
Rgb linear_field(const Vec3& p) {
  return {1 + p.x + 0.5 * p.y + 2 * p.z, 2 - 0.5 * p.x + p.z, 0.5 + p.y + 0.25 * p.x};
}

double relative_difference(const Rgb& a, const Rgb& b) {
  double worst = 0;
  for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(a[c] - b[c]) / std::abs(b[c]));
  return worst;
}

// One leaf per patch and a conforming mesh of each patch cut into a grid of triangles, vertex
// radiosity taken from the field, so linear interpolation over it reproduces the field exactly.
Solution solution_with_field(const Scene& scene, Rgb (*field)(const Vec3&), int cuts = 3) {
  Solution solution;
  solution.scene = &scene;
  ConformingMesh& mesh = solution.mesh;
  for (std::size_t p = 0; p < scene.patches.size(); ++p) {
    const Patch& patch = scene.patches[p];
    solution.patch_leaf_begin.push_back(solution.leaves.size());
    Leaf leaf;
    leaf.patch = static_cast<int>(p);
    leaf.corner_count = patch.corner_count;
    leaf.corners = patch.corners;
    leaf.area = patch.area;
    leaf.radiosity = field(patch.centroid());
    solution.leaves.push_back(leaf);

    mesh.patch_triangle_begin.push_back(mesh.triangles.size());
    const auto base = static_cast<int>(mesh.positions.size());
    auto corner_at = [&](double s, double t) {
      if (patch.corner_count == 4) {
        return (1 - s) * (1 - t) * patch.corners[0] + s * (1 - t) * patch.corners[1] + s * t * patch.corners[2] +
               (1 - s) * t * patch.corners[3];
      }
      // A triangle as a quad whose last two corners coincide.
      return (1 - s) * (1 - t) * patch.corners[0] + s * (1 - t) * patch.corners[1] + t * patch.corners[2];
    };
    for (int j = 0; j <= cuts; ++j) {
      for (int i = 0; i <= cuts; ++i) {
        const Vec3 position = corner_at(double(i) / cuts, double(j) / cuts);
        mesh.positions.push_back(position);
        mesh.radiosity.push_back(field(position));
        mesh.vertex_patch.push_back(static_cast<int>(p));
      }
    }
    auto index = [&](int i, int j) { return base + j * (cuts + 1) + i; };
    for (int j = 0; j < cuts; ++j) {
      for (int i = 0; i < cuts; ++i) {
        mesh.triangles.push_back({index(i, j), index(i + 1, j), index(i + 1, j + 1)});
        mesh.triangle_patch.push_back(static_cast<int>(p));
        if (patch.corner_count == 4 || j + 1 < cuts) {
          mesh.triangles.push_back({index(i, j), index(i + 1, j + 1), index(i, j + 1)});
          mesh.triangle_patch.push_back(static_cast<int>(p));
        }
      }
    }
  }
  solution.patch_leaf_begin.push_back(solution.leaves.size());
  mesh.patch_triangle_begin.push_back(mesh.triangles.size());
  index_patch_triangles(scene, mesh);
  return solution;
}

struct Image {
  int width = 0, height = 0;
  std::vector<float> pixels;  // RGB, top row first
  Rgb at(int x, int row) const {
    const float* p = &pixels[(static_cast<std::size_t>(row) * width + x) * 3];
    return {p[0], p[1], p[2]};
  }
  // Bilinear lookup with OBJ's convention: v = 0 is the bottom of the image.
  Rgb bilinear(const Vec2& uv) const {
    const double x = uv.x * width - 0.5, y = (1 - uv.y) * height - 0.5;
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    const double fx = x - x0, fy = y - y0;
    auto clamped = [&](int xi, int yi) { return at(std::clamp(xi, 0, width - 1), std::clamp(yi, 0, height - 1)); };
    return (1 - fx) * (1 - fy) * clamped(x0, y0) + fx * (1 - fy) * clamped(x0 + 1, y0) +
           (1 - fx) * fy * clamped(x0, y0 + 1) + fx * fy * clamped(x0 + 1, y0 + 1);
  }
};

Image read_exr(const fs::path& file) {
  auto input = OIIO::ImageInput::open(file.string());
  EXPECT_TRUE(input) << file << ": " << OIIO::geterror();
  Image image;
  if (!input) return image;
  const OIIO::ImageSpec& spec = input->spec();
  EXPECT_EQ(spec.nchannels, 3);
  image.width = spec.width;
  image.height = spec.height;
  image.pixels.resize(static_cast<std::size_t>(image.width) * image.height * 3);
  EXPECT_TRUE(input->read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, image.pixels.data()));
  input->close();
  return image;
}

fs::path fresh_directory(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("penumbra_lightmap_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

using UvTriangle = std::array<Vec2, 3>;

double cross2(const Vec2& a, const Vec2& b) { return a.x * b.y - a.y * b.x; }

std::vector<std::array<int, 3>> halves(const Patch& patch) {
  if (patch.corner_count == 4) return {{0, 1, 2}, {0, 2, 3}};
  return {{0, 1, 2}};
}

std::optional<Vec3> barycentric_inside(const UvTriangle& t, const Vec2& p, double tolerance = 1e-12) {
  const double area = cross2(t[1] - t[0], t[2] - t[0]);
  const double b1 = cross2(p - t[0], t[2] - t[0]) / area, b2 = cross2(t[1] - t[0], p - t[0]) / area;
  const Vec3 w(1 - b1 - b2, b1, b2);
  if (w.x < -tolerance || w.y < -tolerance || w.z < -tolerance) return std::nullopt;
  return w;
}

// The surface point of a patch at a UV of the atlas, if the UV lies on the patch.
// A negative tolerance asks for the point to lie strictly inside.
std::optional<Vec3> surface_at(const Patch& patch, const std::array<Vec2, 4>& uv, const Vec2& at,
                               double tolerance = 1e-12) {
  for (const auto& c : halves(patch)) {
    if (const auto w = barycentric_inside({uv[c[0]], uv[c[1]], uv[c[2]]}, at, tolerance)) {
      return w->x * patch.corners[c[0]] + w->y * patch.corners[c[1]] + w->z * patch.corners[c[2]];
    }
  }
  return std::nullopt;
}

// The atlas UV of a surface point on a patch (the point must lie on it).
Vec2 uv_of(const Patch& patch, const std::array<Vec2, 4>& uv, const Vec3& point) {
  for (const auto& c : halves(patch)) {
    const Vec3 a = patch.corners[c[0]], b = patch.corners[c[1]], d = patch.corners[c[2]];
    const Vec3 n = glm::cross(b - a, d - a);
    const double w1 = glm::dot(glm::cross(point - a, d - a), n) / glm::dot(n, n);
    const double w2 = glm::dot(glm::cross(b - a, point - a), n) / glm::dot(n, n);
    const double w0 = 1 - w1 - w2;
    if (w0 >= -1e-12 && w1 >= -1e-12 && w2 >= -1e-12) return w0 * uv[c[0]] + w1 * uv[c[1]] + w2 * uv[c[2]];
  }
  ADD_FAILURE() << "point is not on the patch";
  return Vec2(0.0);
}

const ObjectLightmap& lightmap_of(const LightmapAtlas& atlas, int object) {
  for (const ObjectLightmap& lightmap : atlas.objects) {
    if (lightmap.object == object) return lightmap;
  }
  throw std::runtime_error("object has no lightmap");
}

// Which chart (by its patches' chart index) covers each texel, from a 5x5 grid of points over the
// texel's closed square: -1 none, -2 more than one.
std::vector<int> chart_raster(const Scene& scene, const LightmapAtlas& atlas, const ObjectLightmap& lightmap) {
  const int w = lightmap.width, h = lightmap.height;
  std::vector<int> owner(static_cast<std::size_t>(w) * h, -1);
  for (std::size_t p = 0; p < scene.patches.size(); ++p) {
    const Patch& patch = scene.patches[p];
    if (patch.object != lightmap.object) continue;
    for (const auto& c : halves(patch)) {
      UvTriangle t;
      for (int k = 0; k < 3; ++k) t[k] = atlas.patch_uv[p][c[k]] * Vec2(w, h);
      const int x0 = std::max(0, static_cast<int>(std::floor(std::min({t[0].x, t[1].x, t[2].x}))) - 1);
      const int x1 = std::min(w - 1, static_cast<int>(std::ceil(std::max({t[0].x, t[1].x, t[2].x}))));
      const int y0 = std::max(0, static_cast<int>(std::floor(std::min({t[0].y, t[1].y, t[2].y}))) - 1);
      const int y1 = std::min(h - 1, static_cast<int>(std::ceil(std::max({t[0].y, t[1].y, t[2].y}))));
      for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) {
          bool touched = false;
          for (int sy = 0; sy <= 4 && !touched; ++sy) {
            for (int sx = 0; sx <= 4 && !touched; ++sx) {
              touched = barycentric_inside(t, Vec2(x + sx / 4.0, y + sy / 4.0), 1e-9).has_value();
            }
          }
          if (!touched) continue;
          int& o = owner[static_cast<std::size_t>(y) * w + x];
          const int chart = atlas.patch_chart[p];
          o = (o == -1 || o == chart) ? chart : -2;
        }
      }
    }
  }
  return owner;
}

// Counts the texels whose centre lies on patches of the given chart.
int texels_of_chart(const Scene& scene, const LightmapAtlas& atlas, const ObjectLightmap& lightmap, int chart) {
  int count = 0;
  for (int y = 0; y < lightmap.height; ++y) {
    for (int x = 0; x < lightmap.width; ++x) {
      const Vec2 uv((x + 0.5) / lightmap.width, (y + 0.5) / lightmap.height);
      for (std::size_t p = 0; p < scene.patches.size(); ++p) {
        if (scene.patches[p].object != lightmap.object || atlas.patch_chart[p] != chart) continue;
        if (surface_at(scene.patches[p], atlas.patch_uv[p], uv)) {
          ++count;
          break;
        }
      }
    }
  }
  return count;
}

Scene unit_floor(const std::string& object_name) {
  Scene scene;
  scene.add_material(Material{"grey", Rgb(0.5), Rgb(0.0), 0});
  const int object = scene.add_object(object_name);
  scene.add_polygon({{0, 0, 0}, {0, 0, 1}, {1, 0, 1}, {1, 0, 0}}, 0, object, 1, {0, 1, 2, 3});
  scene.update_bounds();
  return scene;
}

// A floor of 1 x 1 and a wall of 1 x 0.5 standing on its edge z = 0, facing the floor: one object,
// two charts, sharing the seam from (0,0,0) to (1,0,0).
Scene floor_and_wall(const std::string& object_name) {
  Scene scene;
  scene.add_material(Material{"grey", Rgb(0.5), Rgb(0.0), 0});
  const int object = scene.add_object(object_name);
  scene.add_polygon({{0, 0, 0}, {0, 0, 1}, {1, 0, 1}, {1, 0, 0}}, 0, object, 1, {0, 1, 2, 3});
  scene.add_polygon({{0, 0, 0}, {1, 0, 0}, {1, 0.5, 0}, {0, 0.5, 0}}, 0, object, 2, {0, 3, 4, 5});
  scene.update_bounds();
  return scene;
}

// A closed box, each face cut into 2 x 2 quads that share vertex ids: six charts of four faces.
Scene subdivided_box(const std::string& object_name, const Vec3& size) {
  Scene scene;
  scene.add_material(Material{"grey", Rgb(0.5), Rgb(0.0), 0});
  const int object = scene.add_object(object_name);
  std::map<std::array<int, 3>, int> ids;
  auto id_of = [&](const Vec3& p) {
    const std::array<int, 3> key{static_cast<int>(std::lround(p.x * 1000)), static_cast<int>(std::lround(p.y * 1000)),
                                 static_cast<int>(std::lround(p.z * 1000))};
    return ids.emplace(key, static_cast<int>(ids.size())).first->second;
  };
  const std::array<Vec3, 6> normals{Vec3(1, 0, 0), Vec3(-1, 0, 0), Vec3(0, 1, 0),
                                    Vec3(0, -1, 0), Vec3(0, 0, 1), Vec3(0, 0, -1)};
  for (const Vec3& n : normals) {
    // Two axes spanning the face with a x b = n, so the quads run counter-clockwise from outside.
    const Vec3 a = std::abs(n.x) > 0 ? Vec3(0, 1, 0) : Vec3(1, 0, 0);
    const Vec3 b = glm::cross(n, a);
    const Vec3 centre = 0.5 * size + 0.5 * n * size;
    for (int j = 0; j < 2; ++j) {
      for (int i = 0; i < 2; ++i) {
        std::vector<Vec3> corners;
        for (const auto& [s, t] : std::vector<std::pair<int, int>>{{i, j}, {i + 1, j}, {i + 1, j + 1}, {i, j + 1}}) {
          corners.push_back(centre + (0.5 * s - 0.5) * a * size + (0.5 * t - 0.5) * b * size);
        }
        std::vector<int> corner_ids;
        for (const Vec3& c : corners) corner_ids.push_back(id_of(c));
        scene.add_polygon(corners, 0, object, 0, corner_ids);
      }
    }
  }
  scene.update_bounds();
  return scene;
}

// Coarse patches and finely cut ones (whose triangles radiosity_at looks up through a grid).
class TexelCentres : public ::testing::TestWithParam<int> {};

TEST_P(TexelCentres, MatchTheReconstructionOnAGeneratedAtlas) {
  const Scene scene = unit_floor("floor");
  std::vector<std::string> warnings;
  LightmapOptions options;
  options.resolution = 64;
  const LightmapAtlas atlas = build_lightmap_atlas(scene, options, &warnings);
  EXPECT_TRUE(warnings.empty());
  ASSERT_EQ(atlas.objects.size(), 1u);
  const ObjectLightmap& lightmap = atlas.objects[0];
  EXPECT_TRUE(lightmap.generated_uvs);
  EXPECT_EQ(lightmap.file, "lightmaps/floor.exr");
  EXPECT_EQ(std::max(lightmap.width, lightmap.height), 64);

  const Solution solution = solution_with_field(scene, linear_field, GetParam());
  const fs::path dir = fresh_directory("centres" + std::to_string(GetParam()));
  write_lightmaps(solution, atlas, dir);
  const Image image = read_exr(dir / lightmap.file);
  ASSERT_EQ(image.width, lightmap.width);
  ASSERT_EQ(image.height, lightmap.height);

  const Patch& patch = scene.patches[0];
  int checked = 0;
  for (int row = 0; row < image.height; ++row) {
    for (int x = 0; x < image.width; ++x) {
      // Texel (x, row) covers u in [x, x+1]/W and v in 1 - [row+1, row]/H.
      bool whole_texel_on_patch = true;
      for (const Vec2& corner : {Vec2(x, row), Vec2(x + 1, row), Vec2(x, row + 1), Vec2(x + 1, row + 1)}) {
        const Vec2 uv(corner.x / image.width, 1 - corner.y / image.height);
        whole_texel_on_patch = whole_texel_on_patch && surface_at(patch, atlas.patch_uv[0], uv).has_value();
      }
      if (!whole_texel_on_patch) continue;
      const Vec2 centre((x + 0.5) / image.width, 1 - (row + 0.5) / image.height);
      const Vec3 point = *surface_at(patch, atlas.patch_uv[0], centre);
      EXPECT_LT(relative_difference(image.at(x, row), radiosity_at(solution.mesh, 0, point)), 0.01)
          << "texel " << x << ", " << row;
      EXPECT_LT(relative_difference(image.at(x, row), linear_field(point)), 0.01) << "texel " << x << ", " << row;
      ++checked;
    }
  }
  // The floor fills the image but for the gutters and one partly covered row and column.
  EXPECT_GE(checked, (64 - 2 * options.gutter - 2) * (64 - 2 * options.gutter - 2));
}

INSTANTIATE_TEST_SUITE_P(LightmapTest, TexelCentres, ::testing::Values(3, 40));

TEST(LightmapTest, TexelsFollowTheReconstructionOfSolverLeaves) {
  const Scene scene = unit_floor("floor");
  // The floor as 4 x 4 leaves of constant radiosity, smoothed by the solver's own reconstruction.
  Solution solution;
  solution.scene = &scene;
  solution.patch_leaf_begin = {0, 16};
  for (int j = 0; j < 4; ++j) {
    for (int i = 0; i < 4; ++i) {
      Leaf leaf;
      leaf.corner_count = 4;
      leaf.corners = {Vec3(i, 0, j) / 4.0, Vec3(i, 0, j + 1) / 4.0, Vec3(i + 1, 0, j + 1) / 4.0,
                      Vec3(i + 1, 0, j) / 4.0};
      leaf.area = 1.0 / 16;
      leaf.radiosity = linear_field(Vec3(i + 0.5, 0, j + 0.5) / 4.0);
      solution.leaves.push_back(leaf);
    }
  }
  solution.mesh = build_conforming_mesh(scene, solution.leaves, solution.patch_leaf_begin);
  LightmapOptions options;
  options.resolution = 64;
  const LightmapAtlas atlas = build_lightmap_atlas(scene, options, nullptr);
  const fs::path dir = fresh_directory("leaves");
  write_lightmaps(solution, atlas, dir);
  const Image image = read_exr(dir / atlas.objects.at(0).file);
  int checked = 0;
  for (int row = 0; row < image.height; ++row) {
    for (int x = 0; x < image.width; ++x) {
      const Vec2 centre((x + 0.5) / image.width, 1 - (row + 0.5) / image.height);
      const auto point = surface_at(scene.patches[0], atlas.patch_uv[0], centre);
      if (!point || point->x < 0.05 || point->x > 0.95 || point->z < 0.05 || point->z > 0.95) continue;
      // Each texel holds the reconstruction at its centre (to float precision).
      EXPECT_LT(relative_difference(image.at(x, row), radiosity_at(solution.mesh, 0, *point)), 1e-5)
          << "texel " << x << ", " << row;
      ++checked;
    }
  }
  EXPECT_GT(checked, 40 * 40);
}

TEST(LightmapTest, ConnectedCoplanarFacesFormOneChartWithSharedCorners) {
  Scene scene;
  scene.add_material(Material{"grey", Rgb(0.5), Rgb(0.0), 0});
  const int object = scene.add_object("tiles");
  // A 3 x 3 grid of unit tiles on the floor sharing ids, and one tile without ids that meets the
  // grid along an edge by position only.
  auto id = [](int i, int j) { return j * 4 + i; };
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i) {
      scene.add_polygon({{i, 0, j}, {i, 0, j + 1}, {i + 1, 0, j + 1}, {i + 1, 0, j}}, 0, object, 0,
                        {id(i, j), id(i, j + 1), id(i + 1, j + 1), id(i + 1, j)});
    }
  }
  scene.add_polygon({{3, 0, 0}, {3, 0, 1}, {4, 0, 1}, {4, 0, 0}}, 0, object);
  scene.update_bounds();
  const LightmapAtlas atlas = build_lightmap_atlas(scene, LightmapOptions{}, nullptr);
  ASSERT_EQ(atlas.objects.size(), 1u);
  EXPECT_EQ(atlas.objects[0].chart_count, 1);
  // Every pair of corners at one position has one UV, and the map is a similarity (uniform density).
  std::map<std::array<double, 3>, Vec2> uv_at;
  for (std::size_t p = 0; p < scene.patches.size(); ++p) {
    const Patch& patch = scene.patches[p];
    for (int c = 0; c < patch.corner_count; ++c) {
      const auto [it, inserted] = uv_at.emplace(std::array<double, 3>{patch.corners[c].x, patch.corners[c].y,
                                                                      patch.corners[c].z}, atlas.patch_uv[p][c]);
      if (!inserted) {
        EXPECT_LT(glm::length(it->second - atlas.patch_uv[p][c]), 1e-12);
      }
    }
    const Vec2 image(atlas.objects[0].width, atlas.objects[0].height);
    const double side01 = glm::length((atlas.patch_uv[p][1] - atlas.patch_uv[p][0]) * image);
    const double side12 = glm::length((atlas.patch_uv[p][2] - atlas.patch_uv[p][1]) * image);
    EXPECT_NEAR(side01, atlas.objects[0].texel_density, 1e-6 * side01);
    EXPECT_NEAR(side12, atlas.objects[0].texel_density, 1e-6 * side12);
  }
}

TEST(LightmapTest, BilinearLookupsAgreeAcrossASeamBetweenCharts) {
  const Scene scene = floor_and_wall("corner");
  LightmapOptions options;
  options.resolution = 512;
  const LightmapAtlas atlas = build_lightmap_atlas(scene, options, nullptr);
  ASSERT_EQ(atlas.objects.size(), 1u);
  ASSERT_EQ(atlas.objects[0].chart_count, 2);
  ASSERT_NE(atlas.patch_chart[0], atlas.patch_chart[1]);

  const Solution solution = solution_with_field(scene, linear_field);
  const fs::path dir = fresh_directory("seam");
  write_lightmaps(solution, atlas, dir);
  const Image image = read_exr(dir / atlas.objects[0].file);
  for (int k = 1; k < 20; ++k) {
    const Vec3 seam_point(k / 20.0, 0, 0);
    const Rgb on_floor = image.bilinear(uv_of(scene.patches[0], atlas.patch_uv[0], seam_point));
    const Rgb on_wall = image.bilinear(uv_of(scene.patches[1], atlas.patch_uv[1], seam_point));
    EXPECT_LT(relative_difference(on_floor, on_wall), 0.01) << "at x = " << seam_point.x;
    EXPECT_LT(relative_difference(on_floor, linear_field(seam_point)), 0.01) << "at x = " << seam_point.x;
    EXPECT_LT(relative_difference(on_wall, linear_field(seam_point)), 0.01) << "at x = " << seam_point.x;
  }
}

TEST(LightmapTest, NoTexelIsBlackWhenTheFieldIsPositive) {
  const Scene scene = subdivided_box("box", Vec3(1, 2, 0.5));
  LightmapOptions options;
  options.resolution = 128;
  const LightmapAtlas atlas = build_lightmap_atlas(scene, options, nullptr);
  const Solution solution = solution_with_field(scene, linear_field);
  const fs::path dir = fresh_directory("black");
  write_lightmaps(solution, atlas, dir);
  const Image image = read_exr(dir / atlas.objects[0].file);
  ASSERT_GT(image.width, 0);
  for (float value : image.pixels) {
    ASSERT_TRUE(std::isfinite(value));
    ASSERT_GT(value, 0.0f);
  }
}

std::string file_bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(LightmapTest, TexelsAreTheSameBitsForAnyThreadCount) {
  const Scene scene = subdivided_box("box", Vec3(1, 2, 0.5));
  LightmapOptions options;
  options.resolution = 128;
  const LightmapAtlas atlas = build_lightmap_atlas(scene, options, nullptr);
  const Solution solution = solution_with_field(scene, linear_field, 24);
  std::vector<std::string> runs;
  for (std::size_t threads : {1, 2, 5}) {
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    const fs::path dir = fresh_directory("threads" + std::to_string(threads));
    write_lightmaps(solution, atlas, dir);
    runs.push_back(file_bytes(dir / atlas.objects.at(0).file));
  }
  ASSERT_FALSE(runs[0].empty());
  EXPECT_TRUE(runs[1] == runs[0]) << "2 threads differ from 1";
  EXPECT_TRUE(runs[2] == runs[0]) << "5 threads differ from 1";
}

TEST(LightmapTest, ChartsGetTexelsInProportionToTheirArea) {
  const Scene scene = floor_and_wall("corner");
  LightmapOptions options;
  options.resolution = 256;
  const LightmapAtlas atlas = build_lightmap_atlas(scene, options, nullptr);
  const ObjectLightmap& lightmap = atlas.objects.at(0);
  const int floor_texels = texels_of_chart(scene, atlas, lightmap, atlas.patch_chart[0]);
  const int wall_texels = texels_of_chart(scene, atlas, lightmap, atlas.patch_chart[1]);
  const double area_ratio = scene.patches[0].area / scene.patches[1].area;  // 2
  EXPECT_NEAR(static_cast<double>(floor_texels) / wall_texels, area_ratio, 0.1 * area_ratio);
  // And both at the declared density: texels per unit area = density^2.
  const double per_area = lightmap.texel_density * lightmap.texel_density;
  EXPECT_NEAR(floor_texels, per_area * scene.patches[0].area, 0.1 * per_area * scene.patches[0].area);
  EXPECT_NEAR(wall_texels, per_area * scene.patches[1].area, 0.1 * per_area * scene.patches[1].area);
}

TEST(LightmapTest, ChartsDoNotOverlapAndKeepGutters) {
  const Scene scene = subdivided_box("box", Vec3(1, 2, 0.5));
  LightmapOptions options;
  options.resolution = 200;
  const LightmapAtlas atlas = build_lightmap_atlas(scene, options, nullptr);
  const ObjectLightmap& lightmap = atlas.objects.at(0);
  EXPECT_EQ(lightmap.chart_count, 6);
  EXPECT_LE(std::max(lightmap.width, lightmap.height), options.resolution);
  const std::vector<int> owner = chart_raster(scene, atlas, lightmap);
  const int w = lightmap.width, h = lightmap.height;
  int covered = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int chart = owner[static_cast<std::size_t>(y) * w + x];
      ASSERT_NE(chart, -2) << "charts overlap at texel " << x << ", " << y;
      if (chart < 0) continue;
      ++covered;
      // At least two empty texels between this chart and any other, and to the image border.
      ASSERT_TRUE(x >= 2 && y >= 2 && x < w - 2 && y < h - 2) << "texel " << x << ", " << y;
      for (int dy = -2; dy <= 2; ++dy) {
        for (int dx = -2; dx <= 2; ++dx) {
          const int other = owner[static_cast<std::size_t>(y + dy) * w + (x + dx)];
          ASSERT_TRUE(other == -1 || other == chart) << "charts " << chart << " and " << other << " meet near texel "
                                                     << x << ", " << y;
        }
      }
    }
  }
  // Shelf packing of six rectangles still uses a fair share of the image.
  EXPECT_GT(covered, 0.4 * w * h);
}

TEST(LightmapTest, ASurfaceWindingOverItselfIsSplitIntoCharts) {
  Scene scene;
  scene.add_material(Material{"grey", Rgb(0.5), Rgb(0.0), 0});
  const int object = scene.add_object("ramp");
  // A gently rising spiral ramp of one and a half turns: every face is within a few degrees of
  // horizontal and joined to the next, but a single projection would fold the second turn over the
  // first.
  const int steps = 18;
  auto corner = [](int step, double radius) {
    const double angle = step * 3.14159265358979 / 6, height = 0.02 * step;
    return Vec3(radius * std::cos(angle), height, -radius * std::sin(angle));
  };
  for (int k = 0; k < steps; ++k) {
    scene.add_polygon({corner(k, 1), corner(k, 2), corner(k + 1, 2), corner(k + 1, 1)}, 0, object, 0,
                      {2 * k, 2 * k + 1, 2 * k + 3, 2 * k + 2});
  }
  scene.update_bounds();
  const LightmapAtlas atlas = build_lightmap_atlas(scene, LightmapOptions{}, nullptr);
  const ObjectLightmap& lightmap = atlas.objects.at(0);
  EXPECT_GE(lightmap.chart_count, 2);
  EXPECT_LE(lightmap.chart_count, 3);
  for (int owner : chart_raster(scene, atlas, lightmap)) ASSERT_NE(owner, -2);
  // Within a chart, faces must not cover one another either: no texel centre strictly inside two.
  for (int y = 0; y < lightmap.height; y += 2) {
    for (int x = 0; x < lightmap.width; x += 2) {
      const Vec2 uv((x + 0.5) / lightmap.width, (y + 0.5) / lightmap.height);
      int faces = 0;
      for (std::size_t p = 0; p < scene.patches.size(); ++p) {
        faces += surface_at(scene.patches[p], atlas.patch_uv[p], uv, -1e-9).has_value() ? 1 : 0;
      }
      ASSERT_LE(faces, 1) << "texel " << x << ", " << y;
    }
  }
}

TEST(LightmapTest, ATiltedFaceGetsATightChart) {
  Scene scene;
  scene.add_material(Material{"grey", Rgb(0.5), Rgb(0.0), 0});
  const int object = scene.add_object("diamond");
  // A unit square turned 45 degrees about y and tilted: an axis-aligned projection would waste half.
  const Vec3 a = glm::normalize(Vec3(1, 0.3, 1)), n = glm::normalize(glm::cross(a, Vec3(1, 0, -1)));
  const Vec3 b = glm::cross(n, a);
  scene.add_polygon({Vec3(0.0), a, a + b, b}, 0, object);
  scene.update_bounds();
  LightmapOptions options;
  options.resolution = 64;
  const LightmapAtlas atlas = build_lightmap_atlas(scene, options, nullptr);
  const ObjectLightmap& lightmap = atlas.objects.at(0);
  const int texels = texels_of_chart(scene, atlas, lightmap, 0);
  EXPECT_GT(texels, 0.8 * lightmap.width * lightmap.height);
}

TEST(LightmapTest, ValidObjUvsAreKeptAsIs) {
  Scene scene;
  scene.add_material(Material{"grey", Rgb(0.5), Rgb(0.0), 0});
  const int object = scene.add_object("floor");
  // Two triangles that meet along the diagonal in UV as on the surface, u = x and v = z.
  scene.add_polygon({{0, 0, 0}, {0, 0, 1}, {1, 0, 1}}, 0, object, 1, {0, 1, 2}, {{0, 0}, {0, 1}, {1, 1}});
  scene.add_polygon({{0, 0, 0}, {1, 0, 1}, {1, 0, 0}}, 0, object, 2, {0, 2, 3}, {{0, 0}, {1, 1}, {1, 0}});
  scene.update_bounds();
  std::vector<std::string> warnings;
  LightmapOptions options;
  options.resolution = 32;
  const LightmapAtlas atlas = build_lightmap_atlas(scene, options, &warnings);
  EXPECT_TRUE(warnings.empty()) << warnings.front();
  ASSERT_EQ(atlas.objects.size(), 1u);
  EXPECT_FALSE(atlas.objects[0].generated_uvs);
  EXPECT_EQ(atlas.objects[0].width, 32);
  EXPECT_EQ(atlas.objects[0].height, 32);
  for (std::size_t p = 0; p < scene.patches.size(); ++p) {
    for (int c = 0; c < 3; ++c) EXPECT_EQ(atlas.patch_uv[p][c], scene.patches[p].uv[c]);
  }

  // v points up: the top row of the EXR is z near 1, the bottom row z near 0.
  const Solution solution = solution_with_field(scene, linear_field);
  const fs::path dir = fresh_directory("given");
  write_lightmaps(solution, atlas, dir);
  const Image image = read_exr(dir / atlas.objects[0].file);
  for (int row = 1; row < 31; ++row) {
    for (int x = 1; x < 31; ++x) {
      const Vec3 point((x + 0.5) / 32, 0, 1 - (row + 0.5) / 32);
      EXPECT_LT(relative_difference(image.at(x, row), linear_field(point)), 0.01) << "texel " << x << ", " << row;
    }
  }
}

TEST(LightmapTest, OverlappingUvsWarnAndGetAGeneratedAtlas) {
  Scene scene;
  scene.add_material(Material{"grey", Rgb(0.5), Rgb(0.0), 0});
  const int object = scene.add_object("crate");
  // Both faces mapped onto the same UV triangle, as a tiled texture would be.
  scene.add_polygon({{0, 0, 0}, {0, 0, 1}, {1, 0, 1}}, 0, object, 1, {0, 1, 2}, {{0, 0}, {1, 0}, {0, 1}});
  scene.add_polygon({{0, 0, 0}, {1, 0, 1}, {1, 0, 0}}, 0, object, 2, {0, 2, 3}, {{0, 0}, {1, 0}, {0, 1}});
  scene.update_bounds();
  std::vector<std::string> warnings;
  const LightmapAtlas atlas = build_lightmap_atlas(scene, LightmapOptions{}, &warnings);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("object 'crate'"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("overlapping UVs"), std::string::npos) << warnings[0];
  ASSERT_EQ(atlas.objects.size(), 1u);
  EXPECT_TRUE(atlas.objects[0].generated_uvs);
  for (int owner : chart_raster(scene, atlas, atlas.objects[0])) EXPECT_NE(owner, -2);
  // The generated UVs cover the two faces separately: no texel centre lies inside both.
  for (int y = 0; y < atlas.objects[0].height; ++y) {
    for (int x = 0; x < atlas.objects[0].width; ++x) {
      const Vec2 uv((x + 0.5) / atlas.objects[0].width, (y + 0.5) / atlas.objects[0].height);
      const bool on_first = surface_at(scene.patches[0], atlas.patch_uv[0], uv, -1e-9).has_value();
      const bool on_second = surface_at(scene.patches[1], atlas.patch_uv[1], uv, -1e-9).has_value();
      ASSERT_FALSE(on_first && on_second) << "texel " << x << ", " << y;
    }
  }
}

TEST(LightmapTest, OutOfRangeUvsWarnAndAbsentUvsDoNot) {
  Scene scene;
  scene.add_material(Material{"grey", Rgb(0.5), Rgb(0.0), 0});
  const int tiled = scene.add_object("tiled");
  const int plain = scene.add_object("plain");
  scene.add_polygon({{0, 0, 0}, {0, 0, 1}, {1, 0, 1}}, 0, tiled, 1, {}, {{0, 0}, {0, 2}, {2, 2}});
  scene.add_polygon({{0, 1, 0}, {0, 1, 1}, {1, 1, 1}}, 0, plain, 2);
  scene.update_bounds();
  std::vector<std::string> warnings;
  const LightmapAtlas atlas = build_lightmap_atlas(scene, LightmapOptions{}, &warnings);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("object 'tiled': out-of-range UVs"), std::string::npos) << warnings[0];
  EXPECT_TRUE(lightmap_of(atlas, tiled).generated_uvs);
  EXPECT_TRUE(lightmap_of(atlas, plain).generated_uvs);
  for (const auto& uv : atlas.patch_uv) {
    for (const Vec2& c : uv) EXPECT_TRUE(c.x >= 0 && c.x <= 1 && c.y >= 0 && c.y <= 1);
  }
}

TEST(LightmapTest, ObjectsWithoutAreaAreSkippedWithAWarning) {
  Scene scene = unit_floor("floor");
  scene.add_object("nothing here");
  std::vector<std::string> warnings;
  const LightmapAtlas atlas = build_lightmap_atlas(scene, LightmapOptions{}, &warnings);
  ASSERT_EQ(atlas.objects.size(), 1u);
  EXPECT_EQ(atlas.objects[0].object, 0);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("object 'nothing here'"), std::string::npos) << warnings[0];
}

TEST(LightmapTest, FileNamesAreSanitisedAndUnique) {
  Scene scene;
  scene.add_material(Material{"grey", Rgb(0.5), Rgb(0.0), 0});
  const int first = scene.add_object("wall/left side");
  const int second = scene.add_object("wall_left_side");
  scene.add_polygon({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}}, 0, first);
  scene.add_polygon({{0, 0, 1}, {1, 0, 1}, {1, 1, 1}}, 0, second);
  scene.update_bounds();
  LightmapOptions options;
  options.resolution = 16;
  const LightmapAtlas atlas = build_lightmap_atlas(scene, options, nullptr);
  ASSERT_EQ(atlas.objects.size(), 2u);
  EXPECT_EQ(atlas.objects[0].file, "lightmaps/wall_left_side.exr");
  EXPECT_NE(atlas.objects[1].file, atlas.objects[0].file);
  const Solution solution = solution_with_field(scene, linear_field);
  const fs::path dir = fresh_directory("names");
  write_lightmaps(solution, atlas, dir);
  for (const ObjectLightmap& lightmap : atlas.objects) {
    EXPECT_TRUE(std::regex_match(lightmap.file, std::regex("lightmaps/[A-Za-z0-9_.-]+\\.exr"))) << lightmap.file;
    EXPECT_TRUE(fs::is_regular_file(dir / lightmap.file)) << lightmap.file;
  }
}

TEST(LightmapTest, NonFiniteRadiosityAndUnwritableOutputsThrow) {
  const Scene scene = unit_floor("floor");
  const LightmapAtlas atlas = build_lightmap_atlas(scene, LightmapOptions{64, 32, 3}, nullptr);
  Solution solution = solution_with_field(scene, linear_field);
  const fs::path dir = fresh_directory("errors");
  // The output directory's place is taken by a file.
  std::ofstream(dir / "blocked").put('x');
  EXPECT_THROW(write_lightmaps(solution, atlas, dir / "blocked"), OutputError);
  solution.mesh.radiosity[0] = Rgb(std::nan(""));
  EXPECT_THROW(write_lightmaps(solution, atlas, dir), NumericalError);
}

TEST(LightmapTest, OptionsOutOfRangeThrow) {
  const Scene scene = unit_floor("floor");
  EXPECT_THROW(build_lightmap_atlas(scene, LightmapOptions{-1, 512, 3}, nullptr), OptionError);
  EXPECT_THROW(build_lightmap_atlas(scene, LightmapOptions{0, 4, 3}, nullptr), OptionError);
  EXPECT_THROW(build_lightmap_atlas(scene, LightmapOptions{0, 512, 1}, nullptr), OptionError);
  EXPECT_THROW(build_lightmap_atlas(scene, LightmapOptions{1e9, 512, 3}, nullptr), OptionError);
}

TEST(LightmapTest, LightmappedObjReloadsWithTheAtlasUvs) {
  Scene scene = floor_and_wall("corner");
  scene.add_material(Material{"lamp", Rgb(0.0), Rgb(4, 3, 2), 0});
  const int lamp = scene.add_object("lamp");
  scene.add_polygon({{0.25, 0.9, 0.25}, {0.75, 0.9, 0.25}, {0.75, 0.9, 0.75}, {0.25, 0.9, 0.75}}, 1, lamp);
  scene.update_bounds();
  const LightmapAtlas atlas = build_lightmap_atlas(scene, LightmapOptions{}, nullptr);
  const fs::path dir = fresh_directory("obj");
  write_lightmapped_obj(scene, atlas, dir / "scene_lightmapped.obj");

  std::ifstream obj_file(dir / "scene_lightmapped.obj");
  std::stringstream obj_text;
  obj_text << obj_file.rdbuf();
  EXPECT_NE(obj_text.str().find("# lightmap lightmaps/corner.exr"), std::string::npos);
  EXPECT_NE(obj_text.str().find("# lightmap lightmaps/lamp.exr"), std::string::npos);

  const Scene reloaded = load_obj(dir / "scene_lightmapped.obj");
  ASSERT_EQ(reloaded.patches.size(), scene.patches.size());
  ASSERT_EQ(reloaded.objects.size(), 2u);
  EXPECT_EQ(reloaded.objects[0].name, "corner");
  EXPECT_EQ(reloaded.objects[1].name, "lamp");
  for (std::size_t p = 0; p < scene.patches.size(); ++p) {
    const Patch& before = scene.patches[p];
    const Patch& after = reloaded.patches[p];
    ASSERT_EQ(after.corner_count, before.corner_count);
    ASSERT_TRUE(after.has_uv);
    EXPECT_EQ(reloaded.material_of(after).name, scene.material_of(before).name);
    // The OBJ reader keeps single precision.
    for (int c = 0; c < before.corner_count; ++c) {
      EXPECT_LT(glm::length(after.corners[c] - before.corners[c]), 1e-6);
      EXPECT_LT(glm::length(after.uv[c] - atlas.patch_uv[p][c]), 1e-6);
    }
  }
  const Material& lamp_material = reloaded.materials[reloaded.patches.back().material];
  EXPECT_EQ(lamp_material.emission, Rgb(4, 3, 2));
  EXPECT_EQ(reloaded.materials[reloaded.patches.front().material].reflectance, Rgb(0.5));
}

}  // namespace
}  // namespace penumbra

// Clustering (--clusters) against what the solver did not produce: two small parallel squares far
// apart against the exact form factor of directly opposed rectangles (Howell's catalogue, C-11), and
// a finely tessellated cube, where far parts exchange light through cluster links, against the
// solve that links every pair of patches.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>

#include "tests/solver/test_scenes.h"

namespace penumbra {
namespace {

using testing::mean_radiosity;
using testing::settings_for;

// Each quad of `scene` cut into k x k quads, written as an OBJ (objects and materials kept) and loaded.
Scene tessellated(const std::string& name, int k) {
  const std::string dir = std::string(PENUMBRA_SOURCE_DIR) + "/examples/" + name + "/";
  const Scene coarse = load_obj(dir + name + ".obj");
  const std::filesystem::path out = std::filesystem::temp_directory_path() / fmt::format("penumbra_clusters_{}_{}", name, k);
  std::filesystem::create_directories(out);
  std::filesystem::copy_file(dir + name + ".mtl", out / (name + ".mtl"), std::filesystem::copy_options::overwrite_existing);
  std::ofstream obj(out / (name + ".obj"));
  obj << "mtllib " << name << ".mtl\n";
  int vertices = 0;
  for (std::size_t o = 0; o < coarse.objects.size(); ++o) {
    obj << "o " << coarse.objects[o].name << "\n";
    for (const Patch& p : coarse.patches) {
      if (p.object != static_cast<int>(o)) continue;
      obj << "usemtl " << coarse.materials[p.material].name << "\n";
      const auto at = [&](int i, int j) {
        const double u = double(i) / k, v = double(j) / k;
        return (1 - u) * (1 - v) * p.corners[0] + u * (1 - v) * p.corners[1] + u * v * p.corners[2] + (1 - u) * v * p.corners[3];
      };
      for (int j = 0; j <= k; ++j)
        for (int i = 0; i <= k; ++i) obj << fmt::format("v {:.17g} {:.17g} {:.17g}\n", at(i, j).x, at(i, j).y, at(i, j).z);
      const auto id = [&](int i, int j) { return vertices + j * (k + 1) + i + 1; };
      for (int j = 0; j < k; ++j)
        for (int i = 0; i < k; ++i) obj << fmt::format("f {} {} {} {}\n", id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
      vertices += (k + 1) * (k + 1);
    }
  }
  obj.close();
  return load_obj((out / (name + ".obj")).string());
}

// The six-patch values of reference-data.md hold only for unsplit faces (one radiosity each; a face
// cut into pieces is brighter near the lamp), so the tessellated cube checks the clustered solve
// against the unclustered one, patch by patch, where thousands of cluster links carry the light.
TEST(Clusters, TessellatedCubeMatchesTheUnclusteredSolve) {
  const Scene scene = tessellated("cube_top_emitter", 12);
  ASSERT_EQ(scene.patches.size(), 6u * 144u);
  SolverSettings settings = settings_for("ceb", 0.01);
  settings.min_area = 1;  // the patches as they are, so that both solves have the same unknowns
  settings.reconstruction = Reconstruction::smooth;
  settings.clusters = Clustering::off;
  const Solution element_links = solve_scene(scene, settings);
  settings.clusters = Clustering::on;
  const Solution clustered = solve_scene(scene, settings);
  EXPECT_EQ(element_links.stats.cluster_links, 0u);
  EXPECT_GT(clustered.stats.cluster_links, 10000u);
  EXPECT_LT(clustered.stats.links, element_links.stats.links / 2);
  ASSERT_EQ(clustered.leaves.size(), element_links.leaves.size());
  double worst = 0;
  for (std::size_t i = 0; i < clustered.leaves.size(); ++i) {
    if (scene.material_of(scene.patches[clustered.leaves[i].patch]).is_emitter()) continue;
    const double expected = element_links.leaves[i].radiosity.r;
    worst = std::max(worst, std::abs(clustered.leaves[i].radiosity.r - expected) / expected);
  }
  // Each cluster link is a point source within a few per cent of its light, a share of each patch's (1.6% measured).
  EXPECT_LT(worst, 0.025) << "largest relative difference of a patch that does not emit";
  for (const char* face : {"top", "bottom", "side_x0", "side_z1"})
    EXPECT_NEAR(mean_radiosity(clustered, face), mean_radiosity(element_links, face), 0.002 * mean_radiosity(element_links, face)) << face;
}

// F between directly opposed parallel rectangles a x b at distance c (Howell, C-11).
double opposed_rectangles(double a, double b, double c) {
  const double x = a / c, y = b / c;
  const double x1 = std::sqrt(1 + x * x), y1 = std::sqrt(1 + y * y);
  return 2 / (M_PI * x * y) *
         (std::log(x1 * y1 / std::sqrt(1 + x * x + y * y)) + x * y1 * std::atan(x / y1) + y * x1 * std::atan(y / x1) -
          x * std::atan(x) - y * std::atan(y));
}

// A lamp of k x k patches on the unit square at height 10, facing down onto a receiver: the
// receiver's mean radiosity is rho E F.
Scene lamp_over(const std::string& name, int k, const std::string& receiver_faces) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("penumbra_clusters_" + name);
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "far.mtl") << "newmtl light\nKd 0 0 0\nKe 1 1 1\nnewmtl grey\nKd 0.5 0.5 0.5\n";
  std::ofstream obj(dir / "far.obj");
  obj << "mtllib far.mtl\no light\nusemtl light\n";
  for (int j = 0; j <= k; ++j)
    for (int i = 0; i <= k; ++i) obj << fmt::format("v {} 10 {}\n", double(i) / k, double(j) / k);
  const auto id = [&](int i, int j) { return j * (k + 1) + i + 1; };
  for (int j = 0; j < k; ++j)
    for (int i = 0; i < k; ++i) obj << fmt::format("f {} {} {} {}\n", id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
  obj << "o receiver\nusemtl grey\n" << receiver_faces;
  obj.close();
  return load_obj((dir / "far.obj").string());
}

// Two unit squares ten apart, facing: far enough for one cluster link, whose point-source transfer
// is within (side/distance)^2 of the exact F.
TEST(Clusters, FarSquaresMatchTheExactFormFactor) {
  const int k = 8;
  std::string receiver;
  const int first = (k + 1) * (k + 1) + 1;
  for (int j = 0; j <= k; ++j)
    for (int i = 0; i <= k; ++i) receiver += fmt::format("v {} 0 {}\n", double(i) / k, double(j) / k);
  const auto id = [&](int i, int j) { return first + j * (k + 1) + i; };
  for (int j = 0; j < k; ++j)
    for (int i = 0; i < k; ++i) receiver += fmt::format("f {} {} {} {}\n", id(i, j), id(i, j + 1), id(i + 1, j + 1), id(i + 1, j));
  const Scene scene = lamp_over("far_squares", k, receiver);
  const double exact = 0.5 * opposed_rectangles(1, 1, 10);
  SolverSettings settings = settings_for("tebw", 0.01);
  settings.reconstruction = Reconstruction::smooth;
  for (Clustering clusters : {Clustering::on, Clustering::off}) {
    settings.clusters = clusters;
    const Solution s = solve_scene(scene, settings);
    const bool on = clusters == Clustering::on;
    if (on) {
      EXPECT_EQ(s.stats.links, 0u) << "one cluster link carries it all";
    }
    EXPECT_NEAR(mean_radiosity(s, "receiver"), exact, 0.015 * exact) << "clusters " << on;
  }
}

// A single 6 x 6 floor under the lamp is too large to link to it whole: the descent splits it into
// elements, each linked to the lamp's cluster. Exact: the lamp as a point source (its side is a tenth
// of the distance), its kernel integrated over the floor.
TEST(Clusters, LargeReceiverSplitsIntoElementsThatLinkToTheLampsCluster) {
  const Scene scene = lamp_over("large_floor", 8, "v -2.5 0 -2.5\nv -2.5 0 3.5\nv 3.5 0 3.5\nv 3.5 0 -2.5\nf 82 83 84 85\n");
  const int n = 600;
  double integral = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double x = -3 + 6 * (i + 0.5) / n, z = -3 + 6 * (j + 0.5) / n, r2 = 100 + x * x + z * z;
      integral += 100 / (M_PI * r2 * r2) * (36.0 / (n * n));
    }
  const double exact = 0.5 * integral / 36;  // rho x mean over the floor of F(x -> lamp), lamp area 1
  SolverSettings settings = settings_for("tebw", 0.01);
  settings.reconstruction = Reconstruction::smooth;
  const Solution s = solve_scene(scene, settings);
  EXPECT_GT(s.stats.cluster_links, 4u);
  EXPECT_GT(s.stats.elements, 64u + 1u) << "the floor was split";
  EXPECT_NEAR(mean_radiosity(s, "receiver"), exact, 0.01 * exact);
}

// A box standing on that floor, under the lamp: a cluster link would spread the lamp's light evenly
// over a floor element the box half covers, and light would leak under it. The floor under the box
// sees only the backs of the box's faces, so it must stay dark (below 1e-3 of the lit floor).
TEST(Clusters, NoLampLightLeaksUnderABoxStandingOnAFloorLinkedToTheLampsCluster) {
  std::string faces = "v -2.5 0 -2.5\nv -2.5 0 3.5\nv 3.5 0 3.5\nv 3.5 0 -2.5\nf 82 83 84 85\no box\n";
  for (const char* corner : {"0 0 1", "0 1 1", "0 1 0", "0 0 0", "1 0 0", "1 1 0", "1 1 1", "1 0 1"})
    faces += std::string("v ") + corner + "\n";
  faces += "f 86 87 88 89\nf 90 91 92 93\nf 88 87 92 91\nf 88 91 90 89\nf 86 93 92 87\n";
  const Scene scene = lamp_over("box_under_lamp", 8, faces);
  const Solution s = solve_scene(scene, settings_for("tebw", 0.01));
  EXPECT_GT(s.stats.cluster_links, 0u);
  const double lit = 0.5 * 100 / (M_PI * 106.25 * 106.25);  // the floor at (3, 0, 0.5), the lamp as a point
  const int floor = testing::object_index(scene, "receiver");
  int under = 0;
  for (const Leaf& leaf : s.leaves) {
    if (scene.patches[leaf.patch].object != floor) continue;
    bool inside = true;
    for (int i = 0; i < leaf.corner_count; ++i)
      inside = inside && leaf.corners[i].x >= 0 && leaf.corners[i].x <= 1 && leaf.corners[i].z >= 0 && leaf.corners[i].z <= 1;
    if (!inside) continue;
    ++under;
    EXPECT_LT(leaf.radiosity.r, 1e-3 * lit) << "floor leaf under the box at " << leaf.corners[0].x << ", " << leaf.corners[0].z;
  }
  EXPECT_GT(under, 0);
}

}  // namespace
}  // namespace penumbra

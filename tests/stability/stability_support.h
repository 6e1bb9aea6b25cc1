// Shared by the stability tests: scenes built in code, exact leaf averages of analytic form factors,
// private temporary directories, and running the command line.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "solver/refinement/form_factor.h"
#include "solver/pipeline.h"
#include "solver/scene/scene.h"

namespace penumbra::stability {

namespace fs = std::filesystem;

inline fs::path example(const std::string& name) {
  return fs::path(PENUMBRA_SOURCE_DIR) / "examples" / name / (name + ".obj");
}

// A fresh directory per test under the system temp dir, removed when the test ends.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("penumbra_stability_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" +
             std::to_string(getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    fs::permissions(path_, fs::perms::owner_all, fs::perm_options::add, ignored);
    fs::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const fs::path& path() const { return path_; }
  fs::path write(const std::string& name, const std::string& text) const {
    const fs::path file = path_ / name;
    std::ofstream(file, std::ios::binary) << text;
    return file;
  }

 private:
  fs::path path_;
};

inline std::string read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// A scene built in code: materials and objects by name, polygons added with Scene::add_polygon.
struct SceneBuilder {
  Scene scene;

  int material(const std::string& name, Rgb reflectance, Rgb emission = Rgb(0.0)) {
    Material m;
    m.name = name;
    m.reflectance = reflectance;
    m.emission = emission;
    return scene.add_material(m);
  }
  int object(const std::string& name) { return scene.add_object(name); }
  void polygon(const std::vector<Vec3>& corners, int material, int object) {
    scene.add_polygon(corners, material, object, static_cast<int>(scene.patches.size()) + 1);
  }
  // An axis-aligned rectangle in the plane y = height, facing +y (up) or -y (down).
  void horizontal_rectangle(double x0, double x1, double z0, double z1, double height, bool facing_up,
                            int material, int object) {
    if (facing_up)
      polygon({{x0, height, z0}, {x0, height, z1}, {x1, height, z1}, {x1, height, z0}}, material, object);
    else
      polygon({{x0, height, z0}, {x1, height, z0}, {x1, height, z1}, {x0, height, z1}}, material, object);
  }
  Scene finish() {
    scene.update_bounds();
    return scene;
  }
};

inline std::vector<Vec3> corners_of(const Patch& p) { return {p.corners.begin(), p.corners.begin() + p.corner_count}; }
inline std::vector<Vec3> corners_of(const Leaf& l) { return {l.corners.begin(), l.corners.begin() + l.corner_count}; }

inline Vec3 centre_of(const Leaf& leaf) {
  Vec3 sum(0.0);
  for (int i = 0; i < leaf.corner_count; ++i) sum += leaf.corners[i];
  return sum / static_cast<double>(leaf.corner_count);
}

// The mean over a leaf of the exact point-to-polygon form factor to a polygon, by an n x n midpoint
// rule over the leaf's parameter square (quads) or its barycentric sub-triangles (triangles): the
// exact radiosity a piecewise-constant leaf should carry, up to the quadrature's tiny error.
inline double leaf_mean_form_factor(const Leaf& leaf, const Vec3& normal, const std::vector<Vec3>& polygon,
                                    int n = 8) {
  const auto& c = leaf.corners;
  double sum = 0, weight = 0;
  if (leaf.corner_count == 4) {
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const double u = (i + 0.5) / n, v = (j + 0.5) / n;
        const Vec3 p = (1 - u) * (1 - v) * c[0] + u * (1 - v) * c[1] + u * v * c[2] + (1 - u) * v * c[3];
        const Vec3 du = (1 - v) * (c[1] - c[0]) + v * (c[2] - c[3]);
        const Vec3 dv = (1 - u) * (c[3] - c[0]) + u * (c[2] - c[1]);
        const double jacobian = glm::length(glm::cross(du, dv));
        sum += jacobian * point_to_polygon_form_factor(p, normal, polygon);
        weight += jacobian;
      }
  } else {
    for (int i = 0; i < n; ++i)
      for (int j = 0; i + j < n; ++j) {
        const double u = (i + 1.0 / 3) / n, v = (j + 1.0 / 3) / n;
        const Vec3 p = c[0] + u * (c[1] - c[0]) + v * (c[2] - c[0]);
        sum += point_to_polygon_form_factor(p, normal, polygon);
        weight += 1;
      }
  }
  return sum / weight;
}

inline bool finite_rgb(const Rgb& b) { return std::isfinite(b.r) && std::isfinite(b.g) && std::isfinite(b.b); }
inline bool non_negative_rgb(const Rgb& b) { return b.r >= 0 && b.g >= 0 && b.b >= 0; }

// Every leaf and mesh vertex radiosity finite and non-negative, every mesh position finite.
inline void expect_finite_and_non_negative(const Solution& s) {
  for (std::size_t i = 0; i < s.leaves.size(); ++i) {
    ASSERT_TRUE(finite_rgb(s.leaves[i].radiosity)) << "leaf " << i;
    ASSERT_TRUE(non_negative_rgb(s.leaves[i].radiosity)) << "leaf " << i;
    ASSERT_TRUE(std::isfinite(s.leaves[i].area) && s.leaves[i].area > 0) << "leaf " << i;
  }
  for (std::size_t v = 0; v < s.mesh.positions.size(); ++v) {
    ASSERT_TRUE(finite_rgb(s.mesh.positions[v])) << "mesh vertex " << v;
    ASSERT_TRUE(finite_rgb(s.mesh.radiosity[v])) << "mesh vertex " << v;
    ASSERT_TRUE(non_negative_rgb(s.mesh.radiosity[v])) << "mesh vertex " << v;
  }
}

inline int object_named(const Scene& scene, const std::string& name) {
  for (std::size_t o = 0; o < scene.objects.size(); ++o)
    if (scene.objects[o].name == name) return static_cast<int>(o);
  ADD_FAILURE() << "no object " << name << " in " << scene.path;
  return -1;
}

struct CommandResult {
  int exit_code = -1;
  std::string err;  // stderr
};

// Runs `penumbra ARGS` with stderr captured through a file and stdout discarded. With a time limit,
// a run that does not end in time is interrupted (SIGINT, as Ctrl-C) and then exits with 124.
inline CommandResult run_cli(const std::string& args, const fs::path& scratch, int time_limit_seconds = 0) {
  const fs::path err_file = scratch / "stderr.txt";
  const std::string limit =
      time_limit_seconds > 0 ? "timeout -s INT -k 10 " + std::to_string(time_limit_seconds) + " " : std::string();
  const std::string command =
      limit + "'" + PENUMBRA_CLI + "' " + args + " >/dev/null 2>'" + err_file.string() + "'";
  const int status = std::system(command.c_str());
  CommandResult result;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.err = read_text(err_file);
  fs::remove(err_file);
  return result;
}

inline std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

}  // namespace penumbra::stability

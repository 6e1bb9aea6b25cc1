#include "study/receiver_grid.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "solver/hierarchy/element_tree.h"
#include "solver/errors.h"
#include "solver/refinement/sampling.h"
#include "solver/refinement/visibility.h"

namespace penumbra {

ReceiverGrid make_receiver_grid(const Scene& scene, const std::string& receiver, int n) {
  ReceiverGrid grid;
  grid.n = n;
  for (std::size_t o = 0; o < scene.objects.size(); ++o)
    if (scene.objects[o].name == receiver) grid.receiver_object = static_cast<int>(o);
  if (grid.receiver_object < 0) throw Error(fmt::format("{}: no object named '{}'", scene.path, receiver));
  std::vector<const Patch*> patches;
  for (const Patch& p : scene.patches)
    if (p.object == grid.receiver_object) patches.push_back(&p);
  if (patches.empty()) throw Error(fmt::format("{}: object '{}' has no surface", scene.path, receiver));
  const Patch& first = *patches.front();
  grid.normal = first.normal;
  const double tolerance = 1e-6 * scene.size();
  for (const Patch* p : patches)
    for (int i = 0; i < p->corner_count; ++i)
      if (std::abs(glm::dot(p->corners[i] - first.corners[0], grid.normal)) > tolerance || glm::dot(p->normal, grid.normal) < 0.999)
        throw Error(fmt::format("object '{}' is not planar: the study measures planar receivers", receiver));
  const Vec3 u = glm::normalize(first.corners[1] - first.corners[0]);
  const Vec3 v = glm::cross(grid.normal, u);
  double u0 = HUGE_VAL, u1 = -HUGE_VAL, v0 = HUGE_VAL, v1 = -HUGE_VAL;
  for (const Patch* p : patches)
    for (int i = 0; i < p->corner_count; ++i) {
      const Vec3 d = p->corners[i] - first.corners[0];
      u0 = std::min(u0, glm::dot(d, u));
      u1 = std::max(u1, glm::dot(d, u));
      v0 = std::min(v0, glm::dot(d, v));
      v1 = std::max(v1, glm::dot(d, v));
    }
  grid.origin = first.corners[0] + u0 * u + v0 * v;
  grid.u_axis = (u1 - u0) * u;
  grid.v_axis = (v1 - v0) * v;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const Vec3 x = grid.origin + (i + 0.5) / n * grid.u_axis + (j + 0.5) / n * grid.v_axis;
      grid.points.push_back(x);
      const auto patch = locate_patch(scene, x, grid.normal, tolerance);
      grid.patch.push_back(patch && scene.patches[*patch].object == grid.receiver_object ? *patch : -1);
    }
  return grid;
}

std::vector<Rgb> sample_grid(const Solution& solution, const ReceiverGrid& grid) {
  std::vector<Rgb> values(grid.points.size(), Rgb(0.0));
  for (std::size_t k = 0; k < grid.points.size(); ++k)
    if (grid.patch[k] >= 0) values[k] = solution.radiosity_at(grid.patch[k], grid.points[k]);
  return values;
}

std::vector<double> traced_visibility(const Scene& scene, const ReceiverGrid& grid) {
  VisibilityOracle visibility(scene);
  std::vector<double> result(grid.points.size(), 1.0);
  constexpr int rays = 256;
  for (std::size_t k = 0; k < grid.points.size(); ++k) {
    double most_penumbral = 1;
    for (std::size_t e = 0; e < scene.patches.size(); ++e) {
      const Patch& light = scene.patches[e];
      if (!scene.material_of(light).is_emitter() || glm::dot(grid.points[k] - light.corners[0], light.normal) <= 0) continue;
      SampleRng rng(mix_seed(k, e));
      const auto uv = stratified_unit_square(rays, rng);
      int seen = 0;
      for (int start = 0; start < rays; start += 16) {
        Vec3 from[16], to[16];
        bool visible[16];
        for (int i = 0; i < 16; ++i) {
          from[i] = grid.points[k];
          to[i] = polygon_point(light.corners, light.corner_count, uv[start + i].first, uv[start + i].second);
        }
        visibility.visible(from, grid.normal, to, light.normal, 16, visible);
        seen += static_cast<int>(std::count(visible, visible + 16, true));
      }
      const double v = static_cast<double>(seen) / rays;
      if (v * (1 - v) > most_penumbral * (1 - most_penumbral)) most_penumbral = v;
    }
    result[k] = most_penumbral;
  }
  return result;
}

void write_grid_csv(const ReceiverGrid& grid, const std::vector<Rgb>& values, const std::filesystem::path& file) {
  std::ofstream out(file);
  out << "i,j,r,g,b\n";
  for (int j = 0; j < grid.n; ++j)
    for (int i = 0; i < grid.n; ++i) {
      const Rgb& b = values[static_cast<std::size_t>(j) * grid.n + i];
      out << fmt::format("{},{},{},{},{}\n", i, j, b.r, b.g, b.b);
    }
  if (!out) throw OutputError("cannot write " + file.string());
}

std::vector<Rgb> read_grid_csv(const ReceiverGrid& grid, const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file.string(), 0, "cannot open the grid");
  std::vector<Rgb> values(grid.points.size(), Rgb(0.0));
  std::vector<bool> seen(grid.points.size(), false);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    if (++number == 1) continue;
    if (line.empty()) continue;
    std::stringstream fields(line);
    std::string f;
    double v[5];
    int count = 0;
    while (count < 5 && std::getline(fields, f, ',')) v[count++] = std::strtod(f.c_str(), nullptr);
    const int i = static_cast<int>(v[0]), j = static_cast<int>(v[1]);
    if (count != 5 || i < 0 || j < 0 || i >= grid.n || j >= grid.n || !std::isfinite(v[2]) || !std::isfinite(v[3]) || !std::isfinite(v[4]))
      throw InputError(file.string(), number, "expected i,j,r,g,b with 0 <= i, j < the grid's size");
    values[static_cast<std::size_t>(j) * grid.n + i] = Rgb(v[2], v[3], v[4]);
    seen[static_cast<std::size_t>(j) * grid.n + i] = true;
  }
  for (std::size_t k = 0; k < seen.size(); ++k)
    if (!seen[k] && grid.patch[k] >= 0) throw InputError(file.string(), 0, fmt::format("cell {} of the grid is missing", k));
  return values;
}

void write_grid_json(const Scene& scene, const ReceiverGrid& grid, const std::filesystem::path& file) {
  const auto vec = [](const Vec3& v) { return nlohmann::json::array({v.x, v.y, v.z}); };
  const nlohmann::json j = {{"receiver", scene.objects[grid.receiver_object].name}, {"n", grid.n},
                            {"origin", vec(grid.origin)}, {"u_axis", vec(grid.u_axis)},
                            {"v_axis", vec(grid.v_axis)}, {"normal", vec(grid.normal)}};
  std::ofstream out(file);
  out << j.dump(2) << '\n';
  if (!out) throw OutputError("cannot write " + file.string());
}

void write_grid_probes(const ReceiverGrid& grid, const std::filesystem::path& file) {
  std::ofstream out(file);
  out << "x,y,z,nx,ny,nz\n";
  for (std::size_t k = 0; k < grid.points.size(); ++k)
    if (grid.patch[k] >= 0)
      out << fmt::format("{},{},{},{},{},{}\n", grid.points[k].x, grid.points[k].y, grid.points[k].z, grid.normal.x,
                         grid.normal.y, grid.normal.z);
  if (!out) throw OutputError("cannot write " + file.string());
}

}  // namespace penumbra

// The study's measuring grid: N x N cell centres over a planar receiver object (the seed: 64 x 64 over
// the floor), the same points for Penumbra, the references and Cycles.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "solver/scene/scene.h"
#include "solver/solution.h"

namespace penumbra {

struct ReceiverGrid {
  int receiver_object = -1;
  int n = 0;
  Vec3 origin{0.0}, u_axis{0.0}, v_axis{0.0}, normal{0.0};  // cell (i,j) centre: origin + (i+.5)/n u + (j+.5)/n v
  std::vector<Vec3> points;     // cell centres, j-major (j outer, i inner)
  std::vector<int> patch;       // the receiver patch under each point, -1 where the grid overhangs it
  Vec3 point(int i, int j) const { return points[static_cast<std::size_t>(j) * n + i]; }
};

// The receiver's bounding rectangle in its plane, axes along its first edge. Throws Error when the
// object is missing or not planar.
ReceiverGrid make_receiver_grid(const Scene& scene, const std::string& receiver, int n);

// Radiosity of a solution at the grid's points (0 where the grid overhangs the receiver).
std::vector<Rgb> sample_grid(const Solution& solution, const ReceiverGrid& grid);

// Visible fraction of the emitters (the most penumbral one) at each grid point, by 256 rays each:
// the penumbra mask where no exact reference gives it.
std::vector<double> traced_visibility(const Scene& scene, const ReceiverGrid& grid);

// CSV i,j,r,g,b (j-major), and the grid JSON that the Cycles peer reads.
void write_grid_csv(const ReceiverGrid& grid, const std::vector<Rgb>& values, const std::filesystem::path& file);
std::vector<Rgb> read_grid_csv(const ReceiverGrid& grid, const std::filesystem::path& file);
void write_grid_json(const Scene& scene, const ReceiverGrid& grid, const std::filesystem::path& file);
// The valid points as a probe file (x,y,z,nx,ny,nz), for `penumbra bake --probe`.
void write_grid_probes(const ReceiverGrid& grid, const std::filesystem::path& file);

}  // namespace penumbra

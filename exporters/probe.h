// Probes: the solved radiosity at given surface points (input x,y,z,nx,ny,nz; output x,y,z,r,g,b).
#pragma once

#include <filesystem>
#include <vector>

#include "solver/solution.h"

namespace penumbra {

struct ProbePoint {
  Vec3 position;
  Vec3 normal;
  int line;  // in the input file, for messages
};

// Reads a CSV with header x,y,z,nx,ny,nz; throws InputError naming the file and line.
std::vector<ProbePoint> read_probe_points(const std::filesystem::path& file);

// Radiosity at each point, reconstructed like the lightmaps. A point on no surface (within 1e-3 of
// the scene's size, on the side its normal faces) is an InputError naming its line.
std::vector<Rgb> probe_radiosity(const Solution& solution, const std::vector<ProbePoint>& points,
                                 const std::string& file_for_messages);

void write_probe_csv(const std::vector<ProbePoint>& points, const std::vector<Rgb>& radiosity,
                     const std::filesystem::path& file);

}  // namespace penumbra

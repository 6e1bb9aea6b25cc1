#include "exporters/probe.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "solver/errors.h"

namespace penumbra {

std::vector<ProbePoint> read_probe_points(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file.string(), 0, "cannot open the probe file");
  std::string line;
  int number = 0;
  std::vector<ProbePoint> points;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    if (number == 1) {
      if (line != "x,y,z,nx,ny,nz") throw InputError(file.string(), 1, "the header must be x,y,z,nx,ny,nz");
      continue;
    }
    std::stringstream fields(line);
    std::string field;
    double v[6];
    int count = 0;
    while (std::getline(fields, field, ',')) {
      if (count == 6) break;
      char* end = nullptr;
      v[count] = std::strtod(field.c_str(), &end);
      if (end == field.c_str() || !std::isfinite(v[count]))
        throw InputError(file.string(), number, fmt::format("'{}' is not a finite number", field));
      ++count;
    }
    if (count != 6 || std::getline(fields, field, ','))
      throw InputError(file.string(), number, "expected six numbers x,y,z,nx,ny,nz");
    const Vec3 n(v[3], v[4], v[5]);
    if (glm::length(n) == 0) throw InputError(file.string(), number, "the normal is zero");
    points.push_back({Vec3(v[0], v[1], v[2]), glm::normalize(n), number});
  }
  if (number == 0) throw InputError(file.string(), 0, "the probe file is empty (expected the header x,y,z,nx,ny,nz)");
  return points;
}

std::vector<Rgb> probe_radiosity(const Solution& solution, const std::vector<ProbePoint>& points,
                                 const std::string& file_for_messages) {
  const double max_distance = 1e-3 * solution.scene->size();
  std::vector<Rgb> out;
  out.reserve(points.size());
  for (const ProbePoint& p : points) {
    const auto patch = locate_patch(*solution.scene, p.position, p.normal, max_distance);
    if (!patch)
      throw InputError(file_for_messages, p.line, "the point lies on no surface facing its normal");
    out.push_back(solution.radiosity_at(*patch, p.position));
  }
  return out;
}

void write_probe_csv(const std::vector<ProbePoint>& points, const std::vector<Rgb>& radiosity,
                     const std::filesystem::path& file) {
  std::ofstream out(file);
  out << "x,y,z,r,g,b\n";
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Rgb& b = radiosity[i];
    if (!std::isfinite(b.r) || !std::isfinite(b.g) || !std::isfinite(b.b))
      throw NumericalError(fmt::format("probe {} is not finite", i + 1));
    out << fmt::format("{},{},{},{},{},{}\n", points[i].position.x, points[i].position.y, points[i].position.z, b.r, b.g, b.b);
  }
  if (!out) throw OutputError("cannot write " + file.string());
}

}  // namespace penumbra

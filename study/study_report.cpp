#include "study/study_report.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>

#include <fmt/format.h>

#include "solver/errors.h"
#include "solver/refinement/oracle.h"

namespace penumbra {
namespace fs = std::filesystem;

StudyRun StudyRun::penumbra(std::string oracle, double eps, double T) {
  StudyRun r;
  r.method = "penumbra";
  r.oracle = std::move(oracle);
  r.eps = eps;
  r.T = T;
  return r;
}

StudyRun StudyRun::cycles(int samples) {
  StudyRun r;
  r.method = "cycles";
  r.samples = samples;
  return r;
}

std::string StudyRun::label() const {
  if (method == "cycles") return fmt::format("Cycles {} spp", samples);
  const bool weighted = make_refinement_oracle(oracle)->weighted();
  return weighted ? fmt::format("{} T={:g} Feps={:g}", oracle, T, eps) : fmt::format("{} Feps={:g}", oracle, eps);
}

std::string StudyRun::curve_name() const {
  if (method == "cycles") return "Cycles";
  return make_refinement_oracle(oracle)->weighted() ? fmt::format("{} T={:g}", oracle, T) : oracle;
}

double seconds_to_reach(std::vector<const StudyRun*> curve, double target) {
  std::sort(curve.begin(), curve.end(), [](const StudyRun* a, const StudyRun* b) { return a->process < b->process; });
  const StudyRun* previous = nullptr;
  for (const StudyRun* r : curve) {
    if (r->errors.rms <= target) {
      if (!previous || previous->errors.rms <= target || r->errors.rms <= 0) return r->process;
      const double t = std::log(previous->errors.rms / target) / std::log(previous->errors.rms / r->errors.rms);
      return std::exp(std::log(previous->process) + t * std::log(r->process / previous->process));
    }
    previous = r;
  }
  return -1;
}

void write_study_csv(const std::vector<StudyRun>& runs, const fs::path& file) {
  std::ofstream out(file);
  out << "method,oracle,eps,T,samples,links,rays,seconds_load,seconds_refine,seconds_solve,seconds_total,seconds_process,rms,rms_penumbra,max_error,grid_file\n";
  for (const StudyRun& r : runs)
    out << fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", r.method, r.oracle, r.eps, r.T, r.samples, r.links, r.rays,
                       r.load, r.refine, r.solve, r.total, r.process, r.errors.rms, r.errors.rms_penumbra, r.errors.max_abs, r.grid_file);
  if (!out) throw OutputError("cannot write " + file.string());
}

void write_report(const StudyContext& c, const std::vector<StudyRun>& runs, const fs::path& file) {
  std::ofstream out(file);
  out << fmt::format("# Accuracy against time: {}\n\n", fs::path(c.scene_path).filename().string());
  out << fmt::format("- Scene: `{}`, {} patches; receiver `{}`, measured on a {}x{} grid ({} penumbra cells).\n", c.scene_path,
                     c.scene->patches.size(), c.scene->objects[c.grid->receiver_object].name, c.grid->n, c.grid->n, c.penumbra_cells);
  out << fmt::format("- Reference: {}.\n", c.reference);
  if (!c.bake_settings.empty()) out << fmt::format("- Every bake: `{}`.\n", c.bake_settings);
  out << fmt::format("- Machine: {}. Times are wall seconds of each bake as its own process (`seconds_process`).\n", c.machine);
  out << "- Errors are relative to the reference's maximum: RMS over all cells, RMS over penumbra cells (0 < V < 1), maximum.\n\n";
  out << "![error against time](error_vs_time.png)\n\n![links against Feps](links_vs_eps.png)\n\n";
  out << "| run | links | rays | refine s | solve s | process s | RMS | RMS penumbra | max |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const StudyRun& r : runs)
    out << fmt::format("| {} | {} | {} | {:.3f} | {:.3f} | {:.3f} | {:.4g} | {:.4g} | {:.4g} |\n", r.label(), r.links, r.rays, r.refine,
                       r.solve, r.process, r.errors.rms, r.errors.rms_penumbra, r.errors.max_abs);
  // Equal error: the smallest RMS every curve reaches, and what each pays for it.
  std::map<std::string, std::vector<const StudyRun*>> curves;
  for (const StudyRun& r : runs) curves[r.curve_name()].push_back(&r);
  double target = 0;
  for (const auto& [name, curve] : curves) {
    double best = HUGE_VAL;
    for (const StudyRun* r : curve) best = std::min(best, r->errors.rms);
    target = std::max(target, best);
  }
  out << fmt::format("\n## At equal error\n\nSeconds each method needs to reach RMS {:.4g} (the smallest error every method reaches), "
                     "interpolated log-log between its runs:\n\n| method | seconds |\n|---|---|\n", target);
  for (const auto& [name, curve] : curves) {
    const double s = seconds_to_reach(curve, target * (1 + 1e-12));
    out << fmt::format("| {} | {} |\n", name, s < 0 ? std::string("not reached") : fmt::format("{:.3f}", s));
  }
  out << "\n![radiosity](radiosity.png)\n\n![error maps](error_maps.png)\n";
  if (!out) throw OutputError("cannot write " + file.string());
}

std::string machine_description() {
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line, model = "unknown CPU";
  while (std::getline(cpuinfo, line))
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  return fmt::format("{}, {} cores", model, sysconf(_SC_NPROCESSORS_ONLN));
}

}  // namespace penumbra

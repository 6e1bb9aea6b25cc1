#include "plugin/study_command.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "exporters/stats.h"
#include "plugin/output_stage.h"
#include "plugin/progress_display.h"
#include "plugin/subprocess.h"
#include "solver/errors.h"
#include "solver/refinement/oracle.h"
#include "study/error_metrics.h"
#include "study/exact_reference.h"
#include "study/receiver_grid.h"

namespace penumbra {
namespace fs = std::filesystem;
namespace {

struct Run {
  static Run penumbra(std::string oracle, double eps, double T) {
    Run r;
    r.method = "penumbra";
    r.oracle = std::move(oracle);
    r.eps = eps;
    r.T = T;
    return r;
  }
  static Run cycles(int samples) {
    Run r;
    r.method = "cycles";
    r.samples = samples;
    return r;
  }
  std::string method;  // "penumbra" or "cycles"
  std::string oracle;
  double eps = 0, T = 0;
  int samples = 0;
  std::size_t links = 0;
  std::uint64_t rays = 0;
  double load = 0, refine = 0, solve = 0, total = 0, process = 0;
  GridErrors errors;
  std::string grid_file;
  std::string label() const {
    if (method == "cycles") return fmt::format("Cycles {} spp", samples);
    const bool weighted = make_oracle(oracle)->weighted();
    return weighted ? fmt::format("{} T={:g} Feps={:g}", oracle, T, eps) : fmt::format("{} Feps={:g}", oracle, eps);
  }
};

std::string self_executable() { return fs::read_symlink("/proc/self/exe").string(); }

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

std::vector<Rgb> read_probe_values(const fs::path& file, const ReceiverGrid& grid) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  std::vector<Rgb> values(grid.points.size(), Rgb(0.0));
  for (std::size_t k = 0; k < grid.points.size(); ++k) {
    if (grid.patch[k] < 0) continue;
    if (!std::getline(in, line)) throw Error(file.string() + ": fewer rows than grid points");
    std::stringstream fields(line);
    std::string f;
    double v[6];
    for (double& x : v) {
      std::getline(fields, f, ',');
      x = std::strtod(f.c_str(), nullptr);
    }
    values[k] = Rgb(v[3], v[4], v[5]);
  }
  return values;
}

// One bake of the scene as its own process, timed as a user would time it.
struct BakeOutcome {
  nlohmann::json stats;
  std::vector<Rgb> grid;
  double process_seconds;
};

BakeOutcome bake_on_grid(const StudyOptions& o, const std::vector<std::string>& settings, const ReceiverGrid& grid,
                         const fs::path& work, const fs::path& probes) {
  const fs::path out = work / "bake";
  std::vector<std::string> argv{self_executable(), "bake", o.scene, "-o", out.string(), "--probe", probes.string(),
                                "--progress", "plain", "--samples", std::to_string(o.samples), "--lower-bound", o.lower_bound,
                                "--threads", std::to_string(o.threads)};
  argv.insert(argv.end(), settings.begin(), settings.end());
  const fs::path log = work / "bake.log";
  fs::remove(log);
  const ProcessResult r = run_process(argv, log);
  if (interrupt_requested() || r.exit_code == 130) throw Interrupted();
  if (r.exit_code != 0) throw Error(fmt::format("the bake with {} failed: {}", fmt::join(settings, " "), last_line(log)));
  std::ifstream in(out / "stats.json");
  BakeOutcome outcome{nlohmann::json::parse(in), read_probe_values(out / "probe.csv", grid), r.seconds};
  return outcome;
}

std::uint64_t fnv1a(const std::string& bytes, std::uint64_t hash = 1469598103934665603ull) {
  for (unsigned char c : bytes) hash = (hash ^ c) * 1099511628211ull;
  return hash;
}

std::string file_bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

fs::path cache_directory(const StudyOptions& o) {
  if (!o.cache.empty()) return o.cache;
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) return fs::path(xdg) / "penumbra";
  if (const char* home = std::getenv("HOME"); home && *home) return fs::path(home) / ".cache" / "penumbra";
  return fs::temp_directory_path() / "penumbra-cache";
}

// The converged reference (CEB at a tiny Feps and minimum area), cached by the scene's bytes (OBJ and
// every MTL beside it), the settings and the penumbra executable's own bytes (another solver, another
// reference), since it is the slowest run by far.
std::vector<Rgb> converged_reference(const StudyOptions& o, const Scene& scene, const ReceiverGrid& grid, const fs::path& work,
                                     const fs::path& probes, ProgressDisplay& progress, std::string* description) {
  double total_area = 0;
  for (const Patch& p : scene.patches) total_area += p.area;
  const double min_area = 1e-7 * total_area;
  std::string key_text = file_bytes(self_executable()) + file_bytes(o.scene);
  for (const auto& entry : fs::directory_iterator(fs::path(o.scene).parent_path().empty() ? "." : fs::path(o.scene).parent_path()))
    if (entry.path().extension() == ".mtl") key_text += file_bytes(entry.path());
  key_text += fmt::format("|{}|{}|{}|{}|{}|{}", scene.objects[grid.receiver_object].name, grid.n, o.converged_eps, min_area, o.samples, o.lower_bound);
  const fs::path cached = cache_directory(o) / fmt::format("reference-{:016x}.csv", fnv1a(key_text));
  *description = fmt::format("converged: CEB at Feps {:g}, minimum area {:.3g} (1e-7 of the total)", o.converged_eps, min_area);
  if (fs::exists(cached)) {
    *description += ", cached";
    return read_grid_csv(grid, cached);
  }
  progress.note("computing the converged reference (cached afterwards in " + cached.parent_path().string() + ")");
  const BakeOutcome bake = bake_on_grid(o, {"--oracle", "ceb", "--eps", fmt::format("{}", o.converged_eps), "--min-area", fmt::format("{}", min_area)},
                                        grid, work, probes);
  *description += fmt::format(" ({} links, {:.1f} s)", bake.stats["links"].get<std::size_t>(), bake.process_seconds);
  std::error_code ignored;
  fs::create_directories(cached.parent_path(), ignored);
  const fs::path partial = cached.string() + fmt::format(".partial-{}", getpid());
  write_grid_csv(grid, bake.grid, partial);
  fs::rename(partial, cached);
  return bake.grid;
}

void write_mask(const ReceiverGrid& grid, const std::vector<bool>& penumbra, const fs::path& file) {
  std::ofstream out(file);
  out << "i,j,penumbra\n";
  for (int j = 0; j < grid.n; ++j)
    for (int i = 0; i < grid.n; ++i) out << fmt::format("{},{},{}\n", i, j, penumbra[static_cast<std::size_t>(j) * grid.n + i] ? 1 : 0);
}

void write_study_csv(const std::vector<Run>& runs, const fs::path& file) {
  std::ofstream out(file);
  out << "method,oracle,eps,T,samples,links,rays,seconds_load,seconds_refine,seconds_solve,seconds_total,seconds_process,rms,rms_penumbra,max_error,grid_file\n";
  for (const Run& r : runs)
    out << fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", r.method, r.oracle, r.eps, r.T, r.samples, r.links, r.rays,
                       r.load, r.refine, r.solve, r.total, r.process, r.errors.rms, r.errors.rms_penumbra, r.errors.max_abs, r.grid_file);
  if (!out) throw OutputError("cannot write " + file.string());
}

std::string curve_name(const Run& r) {
  if (r.method == "cycles") return "Cycles";
  return make_oracle(r.oracle)->weighted() ? fmt::format("{} T={:g}", r.oracle, r.T) : r.oracle;
}

// Seconds a curve needs to reach a target RMS, interpolated log-log between its runs; < 0 if never.
double seconds_to_reach(std::vector<const Run*> curve, double target) {
  std::sort(curve.begin(), curve.end(), [](const Run* a, const Run* b) { return a->process < b->process; });
  const Run* previous = nullptr;
  for (const Run* r : curve) {
    if (r->errors.rms <= target) {
      if (!previous || previous->errors.rms <= target || r->errors.rms <= 0) return r->process;
      const double t = std::log(previous->errors.rms / target) / std::log(previous->errors.rms / r->errors.rms);
      return std::exp(std::log(previous->process) + t * std::log(r->process / previous->process));
    }
    previous = r;
  }
  return -1;
}

void write_report(const StudyOptions& o, const Scene& scene, const ReceiverGrid& grid, const std::string& reference,
                  const std::vector<Run>& runs, std::size_t penumbra_cells, const fs::path& file) {
  std::ofstream out(file);
  out << fmt::format("# Accuracy against time: {}\n\n", fs::path(o.scene).filename().string());
  out << fmt::format("- Scene: `{}`, {} patches; receiver `{}`, measured on a {}x{} grid ({} penumbra cells).\n", o.scene,
                     scene.patches.size(), scene.objects[grid.receiver_object].name, grid.n, grid.n, penumbra_cells);
  out << fmt::format("- Reference: {}.\n", reference);
  out << fmt::format("- Machine: {}. Times are wall seconds of each bake as its own process (`seconds_process`).\n", machine_description());
  out << "- Errors are relative to the reference's maximum: RMS over all cells, RMS over penumbra cells (0 < V < 1), maximum.\n\n";
  out << "![error against time](error_vs_time.png)\n\n![links against Feps](links_vs_eps.png)\n\n";
  out << "| run | links | rays | refine s | solve s | process s | RMS | RMS penumbra | max |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const Run& r : runs)
    out << fmt::format("| {} | {} | {} | {:.3f} | {:.3f} | {:.3f} | {:.4g} | {:.4g} | {:.4g} |\n", r.label(), r.links, r.rays, r.refine,
                       r.solve, r.process, r.errors.rms, r.errors.rms_penumbra, r.errors.max_abs);
  // Equal error: the smallest RMS every curve reaches, and what each pays for it.
  std::map<std::string, std::vector<const Run*>> curves;
  for (const Run& r : runs) curves[curve_name(r)].push_back(&r);
  double target = 0;
  for (const auto& [name, curve] : curves) {
    double best = HUGE_VAL;
    for (const Run* r : curve) best = std::min(best, r->errors.rms);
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

}  // namespace

void setup_study(CLI::App& app, StudyOptions& o) {
  CLI::App* study = app.add_subcommand("study", "Measure error against time for every oracle, Feps and T, beside Cycles");
  study->add_option("scene", o.scene, "OBJ scene")->required()->check(CLI::ExistingFile);
  study->add_option("-o,--output", o.outdir, "Output directory: study.csv, report.md, plots")->required();
  study->add_option("--oracles", o.oracles, "Oracles to run")->delimiter(',')->capture_default_str();
  study->add_option("--eps", o.eps, "Feps values")->delimiter(',')->capture_default_str();
  study->add_option("--T", o.T, "T values for the weighted oracles")->delimiter(',')->capture_default_str();
  study->add_option("--receiver", o.receiver, "Planar object the error is measured on")->capture_default_str();
  study->add_option("--grid", o.grid, "Cells per side of the measuring grid")->capture_default_str();
  study->add_option("--reference", o.reference, "auto, exact (analytic direct light), converged (CEB at --converged-eps, cached) or a CSV i,j,r,g,b")
      ->capture_default_str();
  study->add_option("--converged-eps", o.converged_eps, "Feps of the converged reference")->capture_default_str();
  study->add_option("--samples", o.samples, "Kernel sample pairs per link")->capture_default_str();
  study->add_option("--lower-bound", o.lower_bound, "sampled or zero (as for bake)")->capture_default_str();
  study->add_option("--threads", o.threads, "Threads per bake (0 = all cores)")->capture_default_str();
  study->add_option("--cycles", o.cycles, "Cycles sample counts to bake beside (needs Blender)")->delimiter(',');
  study->add_option("--blender", o.blender, "The Blender executable")->capture_default_str();
  study->add_option("--cache", o.cache, "Directory of cached converged references");
  study->add_option("--progress", o.progress, "Progress on stderr: auto, bar, plain or json")->capture_default_str();
}

int run_study(const StudyOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  ProgressDisplay progress(parse_progress_style(o.progress));
  for (const std::string& name : o.oracles) make_oracle(name);
  for (double e : o.eps)
    if (!(e > 0)) throw OptionError(fmt::format("--eps {} must be positive", e));
  for (double t : o.T)
    if (!(t >= 0)) throw OptionError(fmt::format("--T {} must be zero or positive", t));
  for (int c : o.cycles)
    if (c < 1) throw OptionError(fmt::format("--cycles {} must be at least 1", c));
  if (o.grid < 2 || o.grid > 1024) throw OptionError(fmt::format("--grid {} must be in 2..1024", o.grid));
  if (o.lower_bound != "sampled" && o.lower_bound != "zero") throw OptionError("--lower-bound: choose sampled or zero");

  const Scene scene = load_obj(o.scene);
  const ReceiverGrid grid = make_receiver_grid(scene, o.receiver, o.grid);
  OutputStage stage(o.outdir);
  const fs::path dir = stage.dir();
  const fs::path work = dir / "work";
  fs::create_directories(work);
  fs::create_directories(dir / "grids");
  const fs::path probes = work / "grid_points.csv";
  write_grid_probes(grid, probes);
  write_grid_json(scene, grid, dir / "grid.json");

  // The reference, and which cells are penumbra.
  std::vector<Rgb> reference(grid.points.size(), Rgb(0.0));
  std::vector<double> visibility;
  std::string reference_description;
  std::string why_not_exact;
  const auto setup = exact_direct_setup(scene, grid.receiver_object, &why_not_exact);
  const bool exact_possible = setup && setup->exact_radiosity;
  if (o.reference == "exact" && !exact_possible)
    throw OptionError("--reference exact: " + (why_not_exact.empty() ? std::string("other surfaces reflect, so direct light is not the whole answer") : why_not_exact));
  if (o.reference == "exact" || (o.reference == "auto" && exact_possible)) {
    for (std::size_t k = 0; k < grid.points.size(); ++k) {
      if (grid.patch[k] < 0) continue;
      const Material& m = scene.material_of(scene.patches[grid.patch[k]]);
      reference[k] = exact_direct_radiosity(*setup, grid.points[k], grid.normal, m.reflectance, m.emission);
      visibility.push_back(exact_direct_light(*setup, grid.points[k], grid.normal).most_penumbral_visibility());
    }
    reference_description = "exact: Lambert's formula over the unoccluded part of each emitter (nothing else reflects)";
  } else {
    progress.update("reference", 0, 1);
    if (o.reference == "auto" || o.reference == "converged")
      reference = converged_reference(o, scene, grid, work, probes, progress, &reference_description);
    else {
      reference = read_grid_csv(grid, o.reference);
      reference_description = "the file " + o.reference;
    }
    const std::vector<double> traced = traced_visibility(scene, grid);
    for (std::size_t k = 0; k < grid.points.size(); ++k)
      if (grid.patch[k] >= 0) visibility.push_back(traced[k]);
    progress.update("reference", 1, 1);
  }
  std::vector<bool> valid(grid.points.size()), penumbra(grid.points.size(), false);
  const auto compact_mask = penumbra_mask(visibility, 1e-9);
  for (std::size_t k = 0, c = 0; k < grid.points.size(); ++k) {
    valid[k] = grid.patch[k] >= 0;
    if (valid[k]) penumbra[k] = compact_mask[c++];
  }
  write_grid_csv(grid, reference, dir / "reference_grid.csv");
  write_mask(grid, penumbra, dir / "penumbra_mask.csv");

  // The runs: every oracle at every Feps, the weighted ones at every T.
  std::vector<Run> runs;
  for (const std::string& oracle : o.oracles)
    for (double eps : o.eps)
      for (double T : make_oracle(oracle)->weighted() ? o.T : std::vector<double>{45})
        runs.push_back(Run::penumbra(oracle, eps, T));
  const std::size_t total = runs.size() + (o.cycles.empty() ? 0 : 1);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    progress.update("study", static_cast<double>(i), static_cast<double>(total));
    Run& r = runs[i];
    const BakeOutcome bake = bake_on_grid(o, {"--oracle", r.oracle, "--eps", fmt::format("{}", r.eps), "--T", fmt::format("{}", r.T)}, grid, work, probes);
    r.samples = o.samples;
    r.links = bake.stats["links"].get<std::size_t>();
    r.rays = bake.stats["rays"].get<std::uint64_t>();
    r.load = bake.stats["seconds"]["load"];
    r.refine = bake.stats["seconds"]["refine"];
    r.solve = bake.stats["seconds"]["solve"];
    r.total = bake.stats["seconds"]["total"];
    r.process = bake.process_seconds;
    r.errors = grid_errors(reference, bake.grid, valid, penumbra);
    r.grid_file = fmt::format("grids/{}_T{:g}_eps{:g}.csv", r.oracle, r.T, r.eps);
    write_grid_csv(grid, bake.grid, dir / r.grid_file);
  }
  if (!o.cycles.empty()) {
    progress.update("study", static_cast<double>(runs.size()), static_cast<double>(total));
    std::vector<std::string> argv{o.blender, "-b", "--factory-startup", "-noaudio", "--python", std::string(PENUMBRA_STUDY_SCRIPTS) + "/cycles_bake.py",
                                  "--", "--scene", o.scene, "--grid", (dir / "grid.json").string(), "--out-dir", (work / "cycles").string(),
                                  "--threads", std::to_string(o.threads > 0 ? o.threads : static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN)))};
    for (int c : o.cycles) argv.insert(argv.end(), {"--samples", std::to_string(c)});
    fs::create_directories(work / "cycles");
    const fs::path log = work / "cycles.log";
    const ProcessResult result = run_process(argv, log);
    if (interrupt_requested()) throw Interrupted();
    if (result.exit_code != 0) throw Error("the Cycles bake failed: " + last_line(log));
    for (int c : o.cycles) {
      Run r = Run::cycles(c);
      std::ifstream timing(work / "cycles" / fmt::format("cycles_{}.json", c));
      const nlohmann::json t = nlohmann::json::parse(timing);
      r.refine = t["bake_seconds"];
      r.total = t["bake_seconds"];
      r.process = t["process_seconds"];
      const std::vector<Rgb> values = read_grid_csv(grid, work / "cycles" / fmt::format("cycles_{}.csv", c));
      r.errors = grid_errors(reference, values, valid, penumbra);
      r.grid_file = fmt::format("grids/cycles_{}.csv", c);
      write_grid_csv(grid, values, dir / r.grid_file);
      runs.push_back(r);
    }
  }
  progress.update("study", static_cast<double>(total), static_cast<double>(total));
  write_study_csv(runs, dir / "study.csv");
  write_report(o, scene, grid, reference_description, runs, std::count(penumbra.begin(), penumbra.end(), true), dir / "report.md");
  fs::remove_all(work);
  const fs::path plot_log = dir / "plot.log";
  const ProcessResult plot = run_process({"/usr/bin/python3", std::string(PENUMBRA_STUDY_SCRIPTS) + "/plot_study.py", dir.string()}, plot_log);
  if (plot.exit_code != 0) throw Error("plotting failed: " + last_line(plot_log));
  fs::remove(plot_log);
  stage.commit();
  progress.done(o.outdir, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return 0;
}

}  // namespace penumbra

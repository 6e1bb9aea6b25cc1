#include "study/study.h"

#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "solver/errors.h"
#include "solver/pipeline.h"
#include "solver/refinement/oracle.h"
#include "study/error_metrics.h"
#include "study/exact_reference.h"
#include "study/reference_cache.h"
#include "study/study_report.h"
#include "study/subprocess.h"

namespace penumbra {
namespace fs = std::filesystem;
namespace {

constexpr const char* kScripts[] = {"cycles_bake.py", "plot_study.py"};

// The shared settings that change a bake's answer, as options ("--transport independent"): the thread
// count does not (same bits), so it neither keys the reference cache nor needs naming in the report.
std::vector<std::string> answer_settings(const SolverSettings& bake) {
  std::vector<std::string> out;
  for (const std::string& name : kSharedBakeSettings)
    if (name != "threads") out.push_back("--" + name + " " + setting_text(bake, solver_setting(name)));
  return out;
}

void validate_study_settings(const StudySettings& o) {
  for (const std::string& name : o.oracles) make_refinement_oracle(name);
  for (double e : o.eps)
    if (!(e > 0)) throw OptionError(fmt::format("--eps {} must be positive", e));
  for (double t : o.T)
    if (!(t >= 0)) throw OptionError(fmt::format("--T {} must be zero or positive", t));
  for (int c : o.cycles)
    if (c < 1) throw OptionError(fmt::format("--cycles {} must be at least 1", c));
  if (o.grid < 2 || o.grid > 1024) throw OptionError(fmt::format("--grid {} must be in 2..1024", o.grid));
  validate_settings(o.bake);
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

void write_mask(const ReceiverGrid& grid, const std::vector<bool>& penumbra, const fs::path& file) {
  std::ofstream out(file);
  out << "i,j,penumbra\n";
  for (int j = 0; j < grid.n; ++j)
    for (int i = 0; i < grid.n; ++i) out << fmt::format("{},{},{}\n", i, j, penumbra[static_cast<std::size_t>(j) * grid.n + i] ? 1 : 0);
}

// One bake of the scene as its own process, timed as a user would time it.
struct BakeOutcome {
  nlohmann::json stats;
  std::vector<Rgb> grid;
  double process_seconds;
};

// Bakes with the study's shared settings and run_settings (the run's own options), into work/bake.
BakeOutcome bake_on_grid(const StudySettings& o, const StudyTools& tools, const std::vector<std::string>& run_settings,
                         const ReceiverGrid& grid, const fs::path& work, const fs::path& probes, const StudyObserver& progress) {
  const fs::path out = work / "bake";
  std::vector<std::string> argv{tools.penumbra.string(), "bake", o.scene, "-o", out.string(), "--probe", probes.string(),
                                "--progress", "plain"};
  for (const std::string& shared : kSharedBakeSettings)
    argv.insert(argv.end(), {"--" + shared, setting_text(o.bake, solver_setting(shared))});
  argv.insert(argv.end(), run_settings.begin(), run_settings.end());
  const fs::path log = work / "bake.log";
  fs::remove(log);
  const ProcessResult r = run_process(argv, log);
  if (progress.cancelled() || r.exit_code == 130) throw Interrupted();
  if (r.exit_code != 0) throw Error(fmt::format("the bake with {} failed: {}", fmt::join(run_settings, " "), last_line(log)));
  std::ifstream in(out / "stats.json");
  BakeOutcome outcome{nlohmann::json::parse(in), read_probe_values(out / "probe.csv", grid), r.seconds};
  return outcome;
}

// The converged reference (CEB at a tiny Feps and minimum area), cached since it is the slowest run by far.
std::vector<Rgb> converged_reference(const StudySettings& o, const StudyTools& tools, const Scene& scene, const ReceiverGrid& grid,
                                     const fs::path& work, const fs::path& probes, StudyObserver& progress, std::string* description) {
  double total_area = 0;
  for (const Patch& p : scene.patches) total_area += p.area;
  const double min_area = 1e-7 * total_area;
  const std::string settings = fmt::format("|{}|{}|{}|{}|{}", scene.objects[grid.receiver_object].name, grid.n, o.converged_eps,
                                           min_area, fmt::join(answer_settings(o.bake), "|"));
  const fs::path cached = cache_directory(o.cache) / cached_reference_name(tools.penumbra, o.scene, settings);
  *description = fmt::format("converged: CEB at Feps {:g}, minimum area {:.3g} (1e-7 of the total)", o.converged_eps, min_area);
  if (fs::exists(cached)) {
    *description += ", cached";
    return read_grid_csv(grid, cached);
  }
  progress.note("computing the converged reference (cached afterwards in " + cached.parent_path().string() + ")");
  const BakeOutcome bake = bake_on_grid(o, tools, {"--oracle", "ceb", "--eps", fmt::format("{}", o.converged_eps), "--min-area", fmt::format("{}", min_area)},
                                        grid, work, probes, progress);
  *description += fmt::format(" ({} links, {:.1f} s)", bake.stats["links"].get<std::size_t>(), bake.process_seconds);
  std::error_code ignored;
  fs::create_directories(cached.parent_path(), ignored);
  const fs::path partial = cached.string() + fmt::format(".partial-{}", getpid());
  write_grid_csv(grid, bake.grid, partial);
  fs::rename(partial, cached);
  return bake.grid;
}

Scene checked_scene(const StudySettings& settings, const StudyTools& tools) {
  validate_study_settings(settings);
  for (const char* script : kScripts)
    if (!fs::exists(tools.scripts / script))
      throw Error(fmt::format("the study's scripts are missing: no {} in {}", script, tools.scripts.string()));
  return load_obj(settings.scene);
}

}  // namespace

Study::Study(StudySettings settings, StudyTools tools)
    : settings_(std::move(settings)),
      tools_(std::move(tools)),
      scene_(checked_scene(settings_, tools_)),
      grid_(make_receiver_grid(scene_, settings_.receiver, settings_.grid)) {}

void Study::run(const fs::path& dir, StudyObserver& progress) const {
  const StudySettings& o = settings_;
  const Scene& scene = scene_;
  const ReceiverGrid& grid = grid_;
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
      reference = converged_reference(o, tools_, scene, grid, work, probes, progress, &reference_description);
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
  std::vector<StudyRun> runs;
  for (const std::string& oracle : o.oracles)
    for (double eps : o.eps)
      for (double T : make_refinement_oracle(oracle)->weighted() ? o.T : std::vector<double>{45})
        runs.push_back(StudyRun::penumbra(oracle, eps, T));
  const std::size_t total = runs.size() + (o.cycles.empty() ? 0 : 1);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    progress.update("study", static_cast<double>(i), static_cast<double>(total));
    StudyRun& r = runs[i];
    const BakeOutcome bake = bake_on_grid(o, tools_, {"--oracle", r.oracle, "--eps", fmt::format("{}", r.eps), "--T", fmt::format("{}", r.T)},
                                          grid, work, probes, progress);
    r.samples = o.bake.samples;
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
    const int threads = o.bake.threads > 0 ? o.bake.threads : static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN));
    std::vector<std::string> argv{o.blender, "-b", "--factory-startup", "-noaudio", "--python", (tools_.scripts / "cycles_bake.py").string(),
                                  "--", "--scene", o.scene, "--grid", (dir / "grid.json").string(), "--out-dir", (work / "cycles").string(),
                                  "--threads", std::to_string(threads)};
    for (int c : o.cycles) argv.insert(argv.end(), {"--samples", std::to_string(c)});
    fs::create_directories(work / "cycles");
    const fs::path log = work / "cycles.log";
    const ProcessResult result = run_process(argv, log);
    if (progress.cancelled()) throw Interrupted();
    if (result.exit_code != 0) throw Error("the Cycles bake failed: " + last_line(log));
    for (int c : o.cycles) {
      StudyRun r = StudyRun::cycles(c);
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
  const StudyContext context{o.scene, &scene, &grid, reference_description,
                             static_cast<std::size_t>(std::count(penumbra.begin(), penumbra.end(), true)), machine_description(),
                             fmt::format("{}", fmt::join(answer_settings(o.bake), " "))};
  write_report(context, runs, dir / "report.md");
  fs::remove_all(work);
  const fs::path plot_log = dir / "plot.log";
  const ProcessResult plot = run_process({"/usr/bin/python3", (tools_.scripts / "plot_study.py").string(), dir.string()}, plot_log);
  if (plot.exit_code != 0) throw Error("plotting failed: " + last_line(plot_log));
  fs::remove(plot_log);
}

}  // namespace penumbra

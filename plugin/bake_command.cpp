#include "plugin/bake_command.h"

#include <chrono>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "exporters/mesh.h"
#include "exporters/probe.h"
#include "exporters/stats.h"
#include "plugin/output_stage.h"
#include "plugin/progress_display.h"
#include "solver/errors.h"
#include "solver/pipeline.h"

namespace penumbra {

void add_solver_options(CLI::App& command, SolverSettings& s, std::string& lower_bound) {
  command.add_option("--oracle", s.oracle, "Refinement criterion: ceb, teb, cebw, tebw (the seed's) or bf (Hanrahan's)")
      ->capture_default_str();
  command.add_option("--eps", s.eps, "Feps: a link is accepted when the oracle's error bound is at most this")
      ->capture_default_str();
  command.add_option("--T", s.T, "Penumbra weight T in W = T V(1-V) + 1 (weighted oracles)")->capture_default_str();
  command.add_option("--samples", s.samples, "Kernel sample pairs per link (stratified, fixed seed)")->capture_default_str();
  command.add_option("--min-area", s.min_area, "Smallest element area, in scene units squared (0 = 1e-5 x total area)")
      ->capture_default_str();
  command.add_option("--lower-bound", lower_bound,
                     "Kernel lower bound: sampled (smallest sample) or zero (the seed's M3/M4 runs; also halves TEB's estimate toward k_max A/2)")
      ->capture_default_str();
  command.add_option("--tol", s.tol, "Stop the solve when the bound on the remaining error, relative to the largest radiosity, is below this")
      ->capture_default_str();
  command.add_option("--threads", s.threads, "Worker threads (0 = all cores); results are identical for any count")
      ->capture_default_str();
  command.add_option("--max-iterations", s.max_iterations, "Solve sweeps at most (reaching it is a warning)")->capture_default_str();
  command.add_option("--max-links", s.max_links, "Link budget (0 = none): beyond it refinement coarsens Feps, with a warning")
      ->capture_default_str();
  command.add_option("--memory-budget", s.memory_budget_mb, "Hierarchy memory budget in MiB (0 = none), likewise")
      ->capture_default_str();
}

LowerBound parse_lower_bound(const std::string& name) {
  if (name == "sampled") return LowerBound::sampled;
  if (name == "zero") return LowerBound::zero;
  throw OptionError(fmt::format("--lower-bound '{}': choose sampled or zero", name));
}

void setup_bake(CLI::App& app, BakeOptions& o) {
  CLI::App* bake = app.add_subcommand("bake", "Solve a scene and write what renderers import");
  bake->add_option("scene", o.scene, "OBJ scene (materials from its MTL: Kd reflectance, Ke emitted radiosity)")->required();
  bake->add_option("-o,--output", o.outdir, "Output directory (replaced as a whole when the bake succeeds)")->required();
  add_solver_options(*bake, o.solver, o.lower_bound);
  bake->add_option("--probe", o.probe, "CSV of points x,y,z,nx,ny,nz: their radiosity goes to OUTDIR/probe.csv");
  bake->add_flag("--vertex-colors", o.vertex_colors, "Write OUTDIR/mesh.gltf beside mesh.ply (crack-free vertex colours)");
  bake->add_flag("--lightmaps", o.lightmaps, "Write OUTDIR/lightmaps/<object>.exr and <scene>_lightmapped.obj");
  bake->add_option("--texel-density", o.lightmap.texel_density, "Lightmap texels per scene unit (0 = from --lightmap-res)")
      ->capture_default_str();
  bake->add_option("--lightmap-res", o.lightmap.resolution, "Longest side of each object's lightmap in texels")->capture_default_str();
  bake->add_flag("--pov", o.pov, "Write OUTDIR/scene.pov for POV-Ray (lightmap mode with --lightmaps)");
  bake->add_option("--camera", o.camera, "Camera JSON for --pov: position, look_direction, up, vertical_fov_degrees");
  bake->add_option("--exposure", o.exposure, "Scale of exported display colours")->capture_default_str();
  bake->add_option("--progress", o.progress, "Progress on stderr: auto, bar, plain or json")->capture_default_str();
}

Camera read_camera(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file, 0, "cannot open the camera file");
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    Camera c;
    const auto vec = [&](const char* key) {
      const auto& a = j.at(key);
      return Vec3(a.at(0).get<double>(), a.at(1).get<double>(), a.at(2).get<double>());
    };
    c.position = vec("position");
    c.direction = vec("look_direction");
    c.up = vec("up");
    c.vertical_fov_degrees = j.at("vertical_fov_degrees").get<double>();
    return c;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(file, 0, std::string("not a camera (position, look_direction, up, vertical_fov_degrees): ") + e.what());
  }
}

int run_bake(const BakeOptions& o) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  ProgressDisplay progress(parse_progress_style(o.progress));
  SolverSettings settings = o.solver;
  settings.lower_bound = parse_lower_bound(o.lower_bound);
  validate_settings(settings);
  if (!(o.exposure > 0)) throw OptionError(fmt::format("--exposure {} must be positive", o.exposure));
  if (o.lightmap.resolution < 8 || o.lightmap.resolution > 16384)
    throw OptionError(fmt::format("--lightmap-res {} must be in 8..16384", o.lightmap.resolution));
  std::optional<Camera> camera;
  if (!o.camera.empty()) camera = read_camera(o.camera);
  std::vector<ProbePoint> probes;
  if (!o.probe.empty()) probes = read_probe_points(o.probe);

  Scene scene = load_obj(o.scene);
  const double load_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  progress.update("load", 1, 1);
  for (const std::string& w : scene.warnings) progress.warn(w);

  EffectPlan plan;
  Solution solution = solve_scene(scene, settings, &progress, &plan);
  solution.stats.seconds.load = load_seconds;
  for (const std::string& note : plan.notes) progress.note(note);

  progress.update("write", 0, 1);
  OutputStage stage(o.outdir);
  write_ply(solution, stage.dir() / "mesh.ply", o.exposure);
  if (o.vertex_colors) write_gltf(solution, stage.dir() / "mesh.gltf", o.exposure);
  if (!probes.empty()) write_probe_csv(probes, probe_radiosity(solution, probes, o.probe), stage.dir() / "probe.csv");
  std::optional<LightmapAtlas> atlas;
  if (o.lightmaps) {
    std::vector<std::string> warnings;
    atlas = build_lightmap_atlas(scene, o.lightmap, &warnings);
    for (const std::string& w : warnings) {
      progress.warn(w);
      solution.stats.warnings.push_back(w);
    }
    write_lightmaps(solution, *atlas, stage.dir());
    const std::string stem = std::filesystem::path(o.scene).stem().string();
    write_lightmapped_obj(scene, *atlas, stage.dir() / (stem + "_lightmapped.obj"));
  }
  if (o.pov) {
    PovOptions pov;
    pov.camera = camera;
    pov.exposure = o.exposure;
    write_pov_scene(solution, pov, atlas ? &*atlas : nullptr, stage.dir());
  }
  if (interrupt_requested()) throw Interrupted();
  solution.stats.seconds.total = std::chrono::duration<double>(Clock::now() - start).count();
  write_json(stats_json(solution, plan), stage.dir() / "stats.json");
  stage.commit();
  progress.update("write", 1, 1);
  progress.done(o.outdir, solution.stats.seconds.total);
  return 0;
}

}  // namespace penumbra

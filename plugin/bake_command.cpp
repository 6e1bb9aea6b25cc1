#include "plugin/bake_command.h"

#include <chrono>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <tbb/global_control.h>

#include "exporters/mesh.h"
#include "exporters/probe.h"
#include "exporters/stats.h"
#include "plugin/output_stage.h"
#include "plugin/progress_display.h"
#include "solver/errors.h"
#include "solver/memory/memory.h"
#include "solver/pipeline.h"

namespace penumbra {

void setup_bake(CLI::App& app, BakeOptions& o) {
  CLI::App* bake = app.add_subcommand("bake", "Solve a scene and write what renderers import");
  bake->add_option("scene", o.scene, "OBJ scene (materials from its MTL: Kd reflectance, Ke emitted radiosity)")->required();
  bake->add_option("-o,--output", o.outdir, "Output directory (replaced as a whole when the bake succeeds)")->required();
  o.solver.add_to(*bake);
  // FILE marks the options whose value is a file: a batch manifest resolves and fingerprints those.
  bake->add_option("--probe", o.probe,
                   "CSV x,y,z,nx,ny,nz: writes OUTDIR/probe.csv (x,y,z,r,g,b), one row per point in order, the radiosity "
                   "of the surface it lies on, reconstructed as the lightmaps are")
      ->type_name("FILE");
  bake->add_flag("--vertex-colors", o.vertex_colors, "also OUTDIR/mesh.gltf (one mesh per object, COLOR_0) beside mesh.ply");
  bake->add_flag("--lightmaps", o.lightmaps, "OUTDIR/lightmaps/<object>.exr and OUTDIR/<scene>_lightmapped.obj with their UVs");
  bake->add_option("--texel-density", o.lightmap.texel_density,
                   "lightmap texels per scene unit; 0 = the largest that fits --lightmap-res")
      ->capture_default_str();
  bake->add_option("--lightmap-res", o.lightmap.resolution, "longest side of each object's lightmap, in texels (8..16384)")
      ->capture_default_str();
  bake->add_flag("--pov", o.pov, "OUTDIR/scene.pov + scene.inc for POV-Ray (lightmap mode with --lightmaps)");
  bake->add_option("--camera", o.camera,
                   "JSON with position, look_direction, up, vertical_fov_degrees (see examples/cornell/camera.json); "
                   "without it, framed around the scene")
      ->type_name("FILE");
  bake->add_option("--exposure", o.exposure, "scale of exported display colours")->capture_default_str();
  add_progress_option(*bake, o.progress);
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
  SolverSettings settings = o.solver.settings();
  validate_settings(settings);
  resolve_memory_budget(settings);  // before loading, so that the share is of what the machine had free
  if (!(o.exposure > 0)) throw OptionError(fmt::format("--exposure {} must be positive", o.exposure));
  if (o.lightmap.resolution < 8 || o.lightmap.resolution > 16384)
    throw OptionError(fmt::format("--lightmap-res {} must be in 8..16384", o.lightmap.resolution));
  std::optional<Camera> camera;
  if (!o.camera.empty()) camera = read_camera(o.camera);
  std::vector<ProbePoint> probes;
  if (!o.probe.empty()) probes = read_probe_points(o.probe);

  // --threads bounds every stage, the exporters' gathering and rasterising included, not only the solve.
  std::optional<tbb::global_control> thread_limit;
  if (settings.threads > 0) thread_limit.emplace(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(settings.threads));

  Scene scene = load_obj(o.scene);
  const double load_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  progress.update("load", 1, 1);
  for (const std::string& w : scene.warnings) progress.warn(w);

  EffectPlan plan;
  Solution solution = solve_scene(scene, settings, &progress, &plan);
  solution.stats.seconds.load = load_seconds;
  for (const std::string& note : plan.notes) progress.note(note);
  progress.note(effects_per_link_note(solution.stats, plan, settings));

  progress.update("write", 0, 1);
  const auto write_start = Clock::now();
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
    write_lightmaps(solution, *atlas, stage.dir(), &progress);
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
  solution.stats.seconds.write = std::chrono::duration<double>(Clock::now() - write_start).count();
  solution.stats.seconds.total = std::chrono::duration<double>(Clock::now() - start).count();
  solution.stats.peak_memory_mib = peak_resident_mib();
  write_json(stats_json(solution, plan, settings), stage.dir() / "stats.json");
  stage.commit();
  progress.update("write", 1, 1);
  progress.done(o.outdir, solution.stats.seconds.total);
  return 0;
}

}  // namespace penumbra

#include "exporters/stats.h"

#include <fstream>
#include <type_traits>

#include "solver/errors.h"

namespace penumbra {
namespace {

nlohmann::json work_json(const VisibilityWork& work) {
  return {{"rays", work.rays}, {"thread_seconds", work.thread_seconds}, {"rays_per_thread_second", work.rays_per_thread_second()}};
}

}  // namespace

nlohmann::json settings_json(const SolverSettings& settings) {
  nlohmann::json document = nlohmann::json::object();
  for (const SolverSettingRow& row : solver_setting_table())
    std::visit(
        [&](auto member) {
          if constexpr (std::is_arithmetic_v<std::decay_t<decltype(settings.*member)>>)
            document[row.name] = settings.*member;
          else
            document[row.name] = setting_text(settings, row);
        },
        row.member);
  return document;
}

nlohmann::json stats_json(const Solution& solution, const EffectPlan& plan, const SolverSettings& settings) {
  const SolveStats& s = solution.stats;
  nlohmann::json objects = nlohmann::json::array();
  for (std::size_t o = 0; o < solution.scene->objects.size(); ++o) {
    double area = 0;
    const Rgb mean = solution.object_mean_radiosity(static_cast<int>(o), &area);
    objects.push_back({{"name", solution.scene->objects[o].name}, {"area", area}, {"mean_radiosity", {mean.r, mean.g, mean.b}}});
  }
  return {
      {"scene", solution.scene->path},
      {"oracle", s.oracle},
      {"eps", s.eps},
      {"T", s.T},
      {"samples", s.samples},
      {"lower_bound", s.lower_bound},
      {"settings", settings_json(settings)},
      {"patches", s.patches},
      {"elements", s.elements},
      {"leaves", s.leaves},
      {"links", s.links},
      {"cluster_links", s.cluster_links},
      {"rays", s.rays},
      {"iterations", s.iterations},
      {"residual", s.residual},
      {"seconds", {{"load", s.seconds.load}, {"plan", s.seconds.plan}, {"refine", s.seconds.refine},
                   {"solve", s.seconds.solve}, {"gather", s.seconds.gather}, {"write", s.seconds.write},
                   {"total", s.seconds.total}}},
      // The final gather's work: link directions it evaluates per point, and the shadow rays of every
      // output read so far (vertices at solve time, then probes and texels).
      {"gather", {{"links", s.gathered_links}, {"rays", solution.gather_rays()}}},
      // Time inside the visibility oracle summed over threads, for rays per second of the visibility work
      // beside `penumbra bench-rays`: the whole bake's so far, and refinement's alone.
      {"visibility", [&] {
         nlohmann::json visibility = work_json(solution.visibility_work());
         visibility["refine"] = work_json(s.refine_visibility);
         return visibility;
       }()},
      {"peak_memory_mib", s.peak_memory_mib},
      // The plan's decisions, then counted per link: links whose rays decide their visibility and links seen
      // whole without rays; elements that cast the penumbra weight's rays, the emitters they cast them
      // toward and the patches found in those emitters' shafts; patches with parts only solids' insides
      // can see, and those parts' area.
      {"effects", {{"visibility", plan.trace_visibility}, {"penumbra_weight", plan.weight_penumbrae},
                   {"channels", plan.channels}, {"notes", plan.notes},
                   {"links_traced", s.links_traced}, {"links_unoccluded", s.links_unoccluded},
                   {"weight_elements_traced", s.weight_elements_traced},
                   {"weight_emitters_traced", s.weight_emitters_traced}, {"weight_occluders", s.weight_occluders},
                   {"covered_patches", s.covered_patches}, {"covered_area", s.covered_area}}},
      {"warnings", s.warnings},
      {"objects", objects},
  };
}

void write_json(const nlohmann::json& document, const std::filesystem::path& file) {
  std::ofstream out(file);
  out << document.dump(2) << '\n';
  if (!out) throw OutputError("cannot write " + file.string());
}

}  // namespace penumbra

#include "solver/pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>

#include <fmt/format.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include "solver/hierarchy/element_tree.h"
#include "solver/errors.h"
#include "solver/gather/final_gather.h"
#include "solver/memory/memory.h"
#include "solver/solve/radiosity_solve.h"
#include "solver/refinement/refinement.h"
#include "solver/refinement/oracle.h"
#include "solver/refinement/uncovered.h"
#include "solver/refinement/visibility.h"

namespace penumbra {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

void warn(SolveStats& stats, ProgressObserver* progress, const std::string& message) {
  stats.warnings.push_back(message);
  if (progress) progress->warn(message);
}


// Per element index, the largest channel of its radiosity relative to the brightest emitter.
std::vector<double> relative_brightness(const std::vector<Rgb>& radiosity, double brightest) {
  std::vector<double> out(radiosity.size());
  for (std::size_t i = 0; i < radiosity.size(); ++i) out[i] = max_channel(radiosity[i]) / brightest;
  return out;
}

struct Refined {
  std::unique_ptr<Hierarchy> hierarchy;
  std::vector<Link> links;
  std::size_t cluster_links = 0;
  SolveResult solve;
  std::uint64_t rays = 0;
  std::size_t elements = 0;
  std::size_t weight_elements_traced = 0, weight_emitters_traced = 0, weight_occluders = 0;
};

// 5480 as "5,480".
std::string grouped(std::size_t n) {
  std::string digits = std::to_string(n), out;
  for (std::size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) out += ',';
    out += digits[i];
  }
  return out;
}

std::string counted(std::size_t n, const char* noun) { return fmt::format("{} {}{}", grouped(n), noun, n == 1 ? "" : "s"); }

Refined refine_and_solve(const Scene& scene, const SolverSettings& settings, const EffectPlan& plan,
                         const RefinementOracle& oracle, const VisibilityOracle* visibility, const ClusterTree* clusters,
                         ProgressObserver* progress, SolveStats& stats) {
  Refined out;
  out.hierarchy = std::make_unique<Hierarchy>(scene, settings.seed);
  // A budget beyond what bytes can count is no budget.
  const std::size_t budget_bytes = settings.memory_budget_mb > (SIZE_MAX >> 20) ? 0 : settings.memory_budget_mb << 20;
  RefinementBudget budget{settings.max_links, budget_bytes};
  Refiner refiner(*out.hierarchy, plan, oracle, settings, visibility, progress, budget, clusters);
  double brightest = 0;
  std::vector<double> patch_brightness;
  for (const Patch& p : scene.patches) brightest = std::max(brightest, max_channel(scene.material_of(p).emission));
  for (const Patch& p : scene.patches) patch_brightness.push_back(max_channel(scene.material_of(p).emission) / brightest);

  auto start = Clock::now();
  out.links = refiner.refine_all(patch_brightness);
  std::uint64_t uncovered_rays = visibility ? measure_uncovered(*out.hierarchy, *visibility) : 0;
  stats.seconds.refine += seconds_since(start);
  start = Clock::now();
  const ClusterLinks cluster_links{clusters, &refiner.cluster_links()};
  out.cluster_links = refiner.cluster_links().size();
  out.solve = solve_radiosity(*out.hierarchy, out.links, plan, settings, progress, cluster_links);
  stats.seconds.solve += seconds_since(start);
  // Brightness-driven refinement (BF) repeats once the sources' radiosity is known.
  for (int round = 0; oracle.brightness_driven() && round < 3; ++round) {
    start = Clock::now();
    const bool split = refiner.refine_again(out.links, relative_brightness(out.solve.radiosity, brightest));
    if (split && visibility) uncovered_rays += measure_uncovered(*out.hierarchy, *visibility);
    stats.seconds.refine += seconds_since(start);
    if (!split) break;
    start = Clock::now();
    out.solve = solve_radiosity(*out.hierarchy, out.links, plan, settings, progress, cluster_links);
    stats.seconds.solve += seconds_since(start);
  }
  out.rays = refiner.rays() + uncovered_rays;
  out.elements = refiner.elements();
  out.weight_elements_traced = refiner.weight_elements_traced();
  out.weight_emitters_traced = refiner.weight_emitters_traced();
  out.weight_occluders = refiner.weight_occluders();
  return out;
}

}  // namespace

void validate_settings(const SolverSettings& s) {
  make_refinement_oracle(s.oracle);
  if (!(s.eps > 0) || !std::isfinite(s.eps)) throw OptionError(fmt::format("--eps {} must be a positive number", s.eps));
  if (!(s.T >= 0) || !std::isfinite(s.T)) throw OptionError(fmt::format("--T {} must be zero or positive", s.T));
  if (s.samples < 1 || s.samples > 1024) throw OptionError(fmt::format("--samples {} must be in 1..1024", s.samples));
  if (!(s.min_area >= 0) || !std::isfinite(s.min_area)) throw OptionError(fmt::format("--min-area {} must be zero (automatic) or positive", s.min_area));
  if (!(s.tol > 0) || !(s.tol < 1)) throw OptionError(fmt::format("--tol {} must be in (0, 1)", s.tol));
  if (s.threads < 0) throw OptionError(fmt::format("--threads {} must be zero (all cores) or positive", s.threads));
  if (s.max_iterations < 1) throw OptionError(fmt::format("--max-iterations {} must be positive", s.max_iterations));
  if (!(s.gather_eps > 0) || !std::isfinite(s.gather_eps)) throw OptionError(fmt::format("--gather-eps {} must be a positive number", s.gather_eps));
  if (s.gather_rays < 1 || s.gather_rays > 4096) throw OptionError(fmt::format("--gather-rays {} must be in 1..4096", s.gather_rays));
  if (s.memory_budget_mb != 0 && s.memory_budget_mb <= kFixedBakeMib)
    throw OptionError(fmt::format("--memory-budget {} must be 0 (automatic) or at least {} MiB: the process itself takes {} MiB before any scene",
                                  s.memory_budget_mb, kFixedBakeMib + 1, kFixedBakeMib));
}

std::string effects_per_link_note(const SolveStats& stats, const EffectPlan& plan, const SolverSettings& settings) {
  // Cluster links are not culled: where visibility is traced, each casts its rays.
  const std::string cluster_links =
      stats.cluster_links == 0 ? ""
      : plan.trace_visibility  ? fmt::format(", and all {}", counted(stats.cluster_links, "cluster link"))
                               : fmt::format(", nor any of {}", counted(stats.cluster_links, "cluster link"));
  if (!plan.trace_visibility)
    return fmt::format("visibility: none of {} needs rays (nothing can occlude){}", counted(stats.links, "link"), cluster_links);
  std::string note = settings.shaft_culling == ShaftCulling::on
                         ? fmt::format("visibility: {} of {} need rays (the rest have empty shafts)", grouped(stats.links_traced), counted(stats.links, "link"))
                         : fmt::format("visibility: all {} need rays (--shaft-culling off)", counted(stats.links, "link"));
  note += cluster_links;
  if (plan.weight_penumbrae) {
    note += fmt::format("; weighting: {}", counted(stats.weight_emitters_traced, "emitter"));
    if (settings.shaft_culling == ShaftCulling::on) note += fmt::format(", {}", counted(stats.weight_occluders, "occluder"));
    note += fmt::format(" (rays from {})", counted(stats.weight_elements_traced, "element"));
  }
  if (stats.covered_patches > 0)
    note += fmt::format("; covered: {:.1f}% of the surface ({}) faces only the inside of solids",
                        100 * stats.covered_area / stats.surface_area,
                        stats.covered_patches == 1 ? std::string("part of 1 patch")
                                                   : fmt::format("parts of {} patches", grouped(stats.covered_patches)));
  return note;
}

void resolve_memory_budget(SolverSettings& settings) {
  if (settings.memory_budget_mb == 0) settings.memory_budget_mb = automatic_memory_budget_mib();
}

Solution solve_scene(const Scene& scene, const SolverSettings& given_settings, ProgressObserver* progress,
                     EffectPlan* plan_out) {
  validate_settings(given_settings);
  SolverSettings settings = given_settings;
  resolve_memory_budget(settings);
  const auto start = Clock::now();
  std::unique_ptr<tbb::global_control> thread_limit;
  if (settings.threads > 0)
    thread_limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                         static_cast<std::size_t>(settings.threads));
  Solution solution;
  solution.scene = &scene;
  SolveStats& stats = solution.stats;
  stats.oracle = settings.oracle;
  stats.eps = settings.eps;
  stats.T = settings.T;
  stats.samples = settings.samples;
  stats.lower_bound = settings.lower_bound == LowerBound::zero ? "zero" : "sampled";
  stats.patches = scene.patches.size();
  for (const std::string& w : scene.warnings) stats.warnings.push_back(w);

  auto oracle = make_refinement_oracle(settings.oracle);
  const EffectPlan plan = plan_effects(scene, oracle->weighted());
  if (plan_out) *plan_out = plan;
  std::unique_ptr<VisibilityOracle> visibility;
  if (plan.trace_visibility) visibility = std::make_unique<VisibilityOracle>(scene);
  std::unique_ptr<ClusterTree> clusters;
  if (settings.clusters == Clustering::on) clusters = std::make_unique<ClusterTree>(scene);
  stats.seconds.plan = seconds_since(start);

  // Over budget, refine again coarser: twice the Feps and four times the minimum area (touching
  // elements refine to the minimum area whatever the Feps), until no element may split at all.
  SolverSettings attempt = settings;
  double largest_patch = 0;
  for (const Patch& p : scene.patches) largest_patch = std::max(largest_patch, p.area);
  attempt.min_area = effective_min_area(scene, settings);
  Refined refined;
  for (;;) {
    try {
      refined = refine_and_solve(scene, attempt, plan, *oracle, visibility.get(), clusters.get(), progress, stats);
      break;
    } catch (const BudgetExceeded& exceeded) {
      if (attempt.min_area > largest_patch && exceeded.memory)
        throw MemoryBudgetError(fmt::format(
            "even unsubdivided, the scene's {} patches need more than the memory budget of {} MiB (--memory-budget)",
            scene.patches.size(), attempt.memory_budget_mb));
      if (attempt.min_area > largest_patch) {
        attempt.max_links = attempt.memory_budget_mb = 0;
        warn(stats, progress, "link or memory budget below what the unsubdivided patches need: solving them unsubdivided");
        continue;
      }
      attempt.eps *= 2;
      attempt.min_area *= 4;
      warn(stats, progress, fmt::format("link or memory budget reached: refining again coarser (Feps {:g}, minimum area {:.3g})",
                                        attempt.eps, attempt.min_area));
    }
  }
  if (!refined.solve.converged)
    warn(stats, progress, fmt::format("the solve stopped after {} sweeps (--max-iterations) with error bound {:.3g} above --tol",
                                      refined.solve.iterations, refined.solve.residual));
  stats.eps = attempt.eps;
  stats.links = refined.links.size();
  for (const Link& l : refined.links) ++(l.unoccluded ? stats.links_unoccluded : stats.links_traced);
  stats.cluster_links = refined.cluster_links;
  stats.rays = refined.rays;
  stats.elements = refined.elements;
  if (visibility) stats.refine_visibility = visibility->work();
  stats.weight_elements_traced = refined.weight_elements_traced;
  stats.weight_emitters_traced = refined.weight_emitters_traced;
  stats.weight_occluders = refined.weight_occluders;
  stats.iterations = refined.solve.iterations;
  stats.residual = refined.solve.residual;

  const Hierarchy& hierarchy = *refined.hierarchy;
  for (int p = 0; p < hierarchy.patch_count(); ++p) {
    solution.patch_leaf_begin.push_back(solution.leaves.size());
    double covered = 0;
    for_each_element(hierarchy.root(p), [&](const Element& e) {
      if (!e.is_leaf()) return;
      covered += (1.0 - e.uncovered) * e.area;
      const Rgb& b = refined.solve.radiosity[e.index];
      if (!std::isfinite(b.r) || !std::isfinite(b.g) || !std::isfinite(b.b) || b.r < 0 || b.g < 0 || b.b < 0)
        throw NumericalError(fmt::format("patch {} (line {}): radiosity is not finite and non-negative", p, scene.patches[p].line));
      solution.leaves.push_back({p, e.corner_count, e.corners, e.area, b});
    });
    stats.covered_patches += covered > 0;
    stats.covered_area += covered;
    stats.surface_area += scene.patches[p].area;
  }
  solution.patch_leaf_begin.push_back(solution.leaves.size());
  stats.leaves = solution.leaves.size();
  solution.mesh = build_conforming_mesh(scene, solution.leaves, solution.patch_leaf_begin);
  if (settings.reconstruction == Reconstruction::gather) {
    const auto gather_start = Clock::now();
    SolvedHierarchy solved{std::move(refined.hierarchy), std::move(refined.links), std::move(refined.solve.radiosity),
                           std::move(refined.solve.leaf_scale), std::move(refined.solve.spread), std::move(refined.solve.cluster_irradiance),
                           std::move(visibility)};
    solution.gather = std::make_shared<const FinalGather>(scene, std::move(solved), settings, progress);
    stats.gathered_links = solution.gather->gathered_links();
    // Vertex colours are gathered too, so that every output shows the same values; at the position
    // as the mesh files store it (single precision), so that a probe there reads the same bits.
    ConformingMesh& mesh = solution.mesh;
    PhaseCounter counter(progress, "vertices", mesh.positions.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, mesh.positions.size(), 256), [&](const auto& range) {
      enable_flush_to_zero();
      for (std::size_t v = range.begin(); v != range.end(); ++v)
        mesh.radiosity[v] = solution.gather->at(mesh.vertex_patch[v], single_precision(mesh.positions[v]));
      counter.add(range.size());
    });
    stats.seconds.gather = seconds_since(gather_start);
  }
  stats.seconds.total = seconds_since(start);
  stats.peak_memory_mib = peak_resident_mib();
  return solution;
}

}  // namespace penumbra

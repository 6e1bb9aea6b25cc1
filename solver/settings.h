// Every knob of the solver. Each is defined once: its default is the member's initialiser in
// SolverSettings, its name and meaning are its row of solver_setting_table(). `penumbra bake --help`
// and stats.json's "settings" are made from the table; tests/options_test.py checks README.md's
// options table against --help.
#pragma once

#include <charconv>
#include <cstddef>
#include <string>
#include <system_error>
#include <type_traits>
#include <variant>
#include <vector>

#include <fmt/format.h>

#include "solver/errors.h"

namespace penumbra {

enum class Transport { independent, mean, midpoint };
enum class Reconstruction { gather, smooth };
enum class LowerBound { sampled, zero };
enum class Clustering { on, off };
enum class ShaftCulling { on, off };
enum class LeafGather { on, off };
enum class WeightedLinks { emitters, all };

struct SolverSettings {
  std::string oracle = "tebw";
  double eps = 0.004;
  double T = 45;
  WeightedLinks weighted_links = WeightedLinks::emitters;
  int samples = 16;
  double min_area = 0;
  LowerBound lower_bound = LowerBound::sampled;
  double tol = 1e-4;
  int threads = 0;
  int max_iterations = 200000;
  std::size_t max_links = 0;
  std::size_t memory_budget_mb = 0;  // 0: resolve_memory_budget sets it from the machine
  Transport transport = Transport::independent;
  Reconstruction reconstruction = Reconstruction::gather;
  double gather_eps = 0.005;
  int gather_rays = 32;
  LeafGather leaf_gather = LeafGather::on;
  Clustering clusters = Clustering::on;
  ShaftCulling shaft_culling = ShaftCulling::on;
  std::size_t seed = 0;
};

template <class Choice>
struct ChoiceName {
  Choice value;
  const char* name;
};

inline const std::vector<ChoiceName<LowerBound>>& choice_names(LowerBound) {
  static const std::vector<ChoiceName<LowerBound>> names{{LowerBound::sampled, "sampled"}, {LowerBound::zero, "zero"}};
  return names;
}
inline const std::vector<ChoiceName<Transport>>& choice_names(Transport) {
  static const std::vector<ChoiceName<Transport>> names{{Transport::independent, "independent"}, {Transport::mean, "mean"}, {Transport::midpoint, "midpoint"}};
  return names;
}
inline const std::vector<ChoiceName<Clustering>>& choice_names(Clustering) {
  static const std::vector<ChoiceName<Clustering>> names{{Clustering::on, "on"}, {Clustering::off, "off"}};
  return names;
}
inline const std::vector<ChoiceName<ShaftCulling>>& choice_names(ShaftCulling) {
  static const std::vector<ChoiceName<ShaftCulling>> names{{ShaftCulling::on, "on"}, {ShaftCulling::off, "off"}};
  return names;
}
inline const std::vector<ChoiceName<LeafGather>>& choice_names(LeafGather) {
  static const std::vector<ChoiceName<LeafGather>> names{{LeafGather::on, "on"}, {LeafGather::off, "off"}};
  return names;
}
inline const std::vector<ChoiceName<WeightedLinks>>& choice_names(WeightedLinks) {
  static const std::vector<ChoiceName<WeightedLinks>> names{{WeightedLinks::emitters, "emitters"}, {WeightedLinks::all, "all"}};
  return names;
}
inline const std::vector<ChoiceName<Reconstruction>>& choice_names(Reconstruction) {
  static const std::vector<ChoiceName<Reconstruction>> names{{Reconstruction::gather, "gather"}, {Reconstruction::smooth, "smooth"}};
  return names;
}

using SettingMember = std::variant<std::string SolverSettings::*, double SolverSettings::*, int SolverSettings::*,
                                   std::size_t SolverSettings::*, LowerBound SolverSettings::*, Transport SolverSettings::*,
                                   Reconstruction SolverSettings::*, Clustering SolverSettings::*,
                                   ShaftCulling SolverSettings::*, LeafGather SolverSettings::*,
                                   WeightedLinks SolverSettings::*>;

struct SolverSettingRow {
  const char* name;      // the option is --name; stats.json's "settings" key is name
  SettingMember member;
  const char* meaning;   // what --help and README.md say
};

// One row per member of SolverSettings, in the order --help lists them.
inline const std::vector<SolverSettingRow>& solver_setting_table() {
  using S = SolverSettings;
  static const std::vector<SolverSettingRow> table{
      {"oracle", &S::oracle,
       "refinement criterion: ceb, teb, cebw, tebw (the seed's four), bf (Hanrahan's brightness-weighted) or "
       "tebw-light (TEBW's bound in units of light: times the receiver's reflectance and the source's radiosity)"},
      {"eps", &S::eps,
       "Feps: a link is accepted when the oracle's error bound is at most this. The bound is per link, so a receiver "
       "with many links (a floor just under an emitter far larger than it) can be off by more: see docs/results.md, "
       "\"Hard cases\". The seed's tables use 0.01 with --weighted-links all (scripts/reproduce_tables.py)"},
      {"T", &S::T, "penumbra weight in W = T·V(1−V) + 1 (weighted oracles only)"},
      {"weighted-links", &S::weighted_links,
       "the links whose bound the penumbra weight multiplies (weighted oracles only): emitters = only links from "
       "emitters, whose shadows the weight measures (default); all = every link into the receiver, as in the seed. "
       "The Cornell box at the defaults (Feps 0.004): 306k links, 1.2 s, every face within 0.9% of the path tracer "
       "over seeds 0-4; all at the seed's Feps 0.01: 779k links, 2.5 s, within 1.2% (docs/results.md)"},
      {"samples", &S::samples, "kernel sample pairs per link (stratified, fixed seed)"},
      {"min-area", &S::min_area, "smallest element area in scene units²; 0 means 1e-5 × the scene's total area"},
      {"lower-bound", &S::lower_bound,
       "sampled: the kernel's lower bound is its smallest sample. zero: the seed's M3/M4 setting, k_min = 0 in the "
       "bound and in TEB's middle value, so TEB transports k_max·A/2 (biased high); offered for reproducing the seed"},
      {"tol", &S::tol,
       "the solve stops when the bound on its remaining error, ‖ΔB‖·g/(1−g) with g the largest share of its light a leaf passes on (ρ times its form-factor sum), is below this fraction of the largest "
       "reflected radiosity (emission excluded)"},
      {"threads", &S::threads, "worker threads (0 = all cores); results are the same bits for any count"},
      {"max-iterations", &S::max_iterations, "solve sweeps at most (reaching it is a warning)"},
      {"max-links", &S::max_links,
       "link budget (0 = none); when reached, refinement starts again coarser (twice the Feps, four times the "
       "minimum area), with a warning, down to unsubdivided patches"},
      {"memory-budget", &S::memory_budget_mb,
       "budget of the bake's estimated memory in MiB; 0 = automatic: 75% of the memory available when the bake "
       "starts (MemAvailable, within a container's limit), written to stats.json as the MiB it came to; "
       "otherwise at least 33 (the process itself takes 32 MiB before any scene). When reached, the same as for "
       "--max-links; when even unsubdivided patches exceed it, the bake stops with exit code 7. A value above the "
       "machine's memory lifts it (and risks the kernel's OOM killer)"},
      {"transport", &S::transport,
       "form factor a link carries: independent = the mean over a second, fresh draw of sample pairs and rays "
       "(Lambert's point-to-polygon form factor where elements touch), free of the low bias of the samples that "
       "accepted the link (default); mean = those samples' kernel mean <k>·Aj; midpoint = TEB's middle value "
       "(k_max+k_min)/2·Aj for teb/tebw, as in the seed's tables"},
      {"reconstruction", &S::reconstruction,
       "values at output points: gather = final gather at each texel, vertex and probe of every link's light, with "
       "shadow rays toward every emitter and along the links whose light may vary over their receiver (default); "
       "smooth = linear interpolation of the leaves over the crack-free mesh"},
      {"gather-eps", &S::gather_eps,
       "per element, shadow rays at each point along its links whose light may vary most over it, until what the "
       "others may vary by, together, is within this fraction of the largest reflected radiosity (emission "
       "excluded); elsewhere a link's samples' visible fraction stands"},
      {"gather-rays", &S::gather_rays,
       "shadow rays from each point toward each emitter, a quarter as many toward each other source of a traced "
       "link its samples saw partly blocked; where they disagree, four times as many toward an emitter, twice as many "
       "toward another source"},
      {"leaf-gather", &S::leaf_gather,
       "on: before the outputs, the final gather runs once at the centre of every leaf light can reach, and those "
       "values replace the solve's, so that output points read sources whose radiosity carries each link's exact "
       "form factor at the leaf, not its average over the link's receiver (matters at contacts: the floor along a "
       "wall, beside a box); off: outputs read the solve's leaves (reconstruction gather only)"},
      {"clusters", &S::clusters,
       "on: refinement starts from a hierarchy of clusters over the patches, and groups of surfaces far enough apart "
       "that no point of one can see more than Feps of the other's area (A/(π d²)) exchange light through one cluster "
       "link instead of a link per pair of patches; off: every facing pair of patches is refined (n² pairs)"},
      {"shaft-culling", &S::shaft_culling,
       "on: a link, or an element's penumbra weight toward an emitter, whose shaft (the hull of the two pieces of "
       "surface) is found to hold no patch sees its source whole and casts no rays (Haines & Wallace 1994; each search "
       "has a budget, and pairs that cannot split are searched only under a pair that did); off: rays for every one, "
       "the brute force that tests compare against. Cluster links (--clusters) are not culled: each traces its --samples rays"},
      {"seed", &S::seed,
       "salt of every sampled draw (kernel samples, shadow rays); each seed gives the same bits on every run and thread "
       "count, and another, equally valid draw: the spread of results over seeds is the bake's sampling error"},
  };
  return table;
}

// The row of option --name; throws Error for a name the table lacks (a bug in the caller).
inline const SolverSettingRow& solver_setting(const std::string& name) {
  for (const SolverSettingRow& row : solver_setting_table())
    if (name == row.name) return row;
  throw Error("no solver setting is named '" + name + "'");
}

// A setting's value as the command line writes it: "0.01", "tebw", "mean".
inline std::string setting_text(const SolverSettings& settings, const SolverSettingRow& row) {
  return std::visit(
      [&](auto member) -> std::string {
        using Value = std::decay_t<decltype(settings.*member)>;
        if constexpr (std::is_enum_v<Value>) {
          for (const auto& choice : choice_names(Value{}))
            if (choice.value == settings.*member) return choice.name;
          throw Error(fmt::format("--{} holds a value without a name", row.name));
        } else {
          return fmt::format("{}", settings.*member);
        }
      },
      row.member);
}

// Sets one setting from its command-line text; throws OptionError saying what the option takes.
// Ranges are checked by validate_settings (solver/pipeline.h).
inline void set_setting(SolverSettings& settings, const SolverSettingRow& row, const std::string& text) {
  std::visit(
      [&](auto member) {
        using Value = std::decay_t<decltype(settings.*member)>;
        if constexpr (std::is_same_v<Value, std::string>) {
          settings.*member = text;
        } else if constexpr (std::is_enum_v<Value>) {
          std::string names;
          for (const auto& choice : choice_names(Value{})) {
            if (text == choice.name) {
              settings.*member = choice.value;
              return;
            }
            names += names.empty() ? choice.name : std::string(" or ") + choice.name;
          }
          throw OptionError(fmt::format("--{} '{}': choose {}", row.name, text, names));
        } else {
          Value value{};
          const char* end = text.data() + text.size();
          const auto [stop, error] = std::from_chars(text.data(), end, value);
          if (text.empty() || error != std::errc() || stop != end)
            throw OptionError(fmt::format("--{} '{}': expected {}", row.name, text,
                                          std::is_floating_point_v<Value> ? "a number"
                                          : std::is_signed_v<Value>       ? "a whole number"
                                                                          : "a whole number, zero or more"));
          settings.*member = value;
        }
      },
      row.member);
}

}  // namespace penumbra

#include "solver/solve/radiosity_solve.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include "solver/errors.h"

namespace penumbra {
namespace {

struct Incoming {
  int source;
  float form_factor;  // as the link holds it
};

// The hierarchy flattened for the sweeps: children and incoming links by element index.
struct FlatHierarchy {
  std::vector<const Element*> elements;
  std::vector<std::size_t> patch_begin;           // elements of patch p: [patch_begin[p], patch_begin[p+1])
  std::vector<std::size_t> incoming_begin;        // links into element e: [incoming_begin[e], ...[e+1])
  std::vector<Incoming> incoming;
  std::vector<double> leaf_scale;                 // per element: the correction of its form factor sum
  // Per element: its area over the area of its uncovered part (Element::uncovered), 0 where none is
  // uncovered. A link's form factor is a mean over the whole element, of which only the uncovered part
  // receives: that part gets the light times this.
  std::vector<double> spread;
  std::vector<double> uncovered_area;             // per element: the uncovered part's area
  std::vector<double> cluster_form_factors;       // per element: the sum of its cluster links' form factors
  double largest_gain = 0;                        // over leaves: reflectance x scaled form-factor sum
};

// Where form factors may sum past 1 by sampling noise, a leaf may pass on at most this share of the
// light that reaches it, so that the solve always contracts.
constexpr double kLargestGain = 0.95;

// A leaf gathers through its own links and its ancestors'; their form factors sum to S. In a closed
// environment S is 1 exactly, and sampling errors are corrected to that. Elsewhere S may exceed the
// true sum, at most 1, by sampling noise alone; capping it at 1 would bias every receiver that sees
// surfaces almost all round (a corner, a block on a floor) low, so it is capped only where the leaf
// would then pass on more than kLargestGain of its light. Returns the largest gain rho x S, scaled.
double set_leaf_scales(FlatHierarchy& flat, const Element& e, double parent_sum, bool closed, double rho) {
  double own = flat.cluster_form_factors[e.index];
  for (std::size_t i = flat.incoming_begin[e.index]; i < flat.incoming_begin[e.index + 1]; ++i) own += flat.incoming[i].form_factor;
  const double sum = parent_sum + flat.spread[e.index] * own;
  if (e.is_leaf()) {
    const double largest_sum = closed ? 1.0 : std::max(1.0, rho > 0 ? kLargestGain / rho : 1.0);
    flat.leaf_scale[e.index] = sum > 0 && (closed || sum > largest_sum) ? largest_sum / sum : 1;
    return rho * sum * flat.leaf_scale[e.index];
  }
  double gain = 0;
  for (const auto& child : e.children) gain = std::max(gain, set_leaf_scales(flat, *child, sum, closed, rho));
  return gain;
}

FlatHierarchy flatten(const Hierarchy& hierarchy, const std::vector<Link>& links, bool closed,
                      const ClusterTransfer* clusters) {
  FlatHierarchy flat;
  for (int p = 0; p < hierarchy.patch_count(); ++p) {
    flat.patch_begin.push_back(flat.elements.size());
    for_each_element(hierarchy.root(p), [&](const Element& e) { flat.elements.push_back(&e); });
  }
  flat.patch_begin.push_back(flat.elements.size());
  std::vector<std::size_t> count(flat.elements.size() + 1, 0);
  for (const Link& l : links) {
    if (l.form_factor > 0) ++count[l.receiver->index];
    if (l.reverse_form_factor > 0) ++count[l.source->index];
  }
  flat.incoming_begin.assign(flat.elements.size() + 1, 0);
  for (std::size_t e = 0; e < flat.elements.size(); ++e) flat.incoming_begin[e + 1] = flat.incoming_begin[e] + count[e];
  flat.incoming.resize(flat.incoming_begin.back());
  std::vector<std::size_t> fill(flat.incoming_begin.begin(), flat.incoming_begin.end() - 1);
  for (const Link& l : links) {
    if (l.form_factor > 0) flat.incoming[fill[l.receiver->index]++] = {l.source->index, l.form_factor};
    if (l.reverse_form_factor > 0) flat.incoming[fill[l.source->index]++] = {l.receiver->index, l.reverse_form_factor};
  }
  flat.leaf_scale.assign(flat.elements.size(), 1.0);
  flat.uncovered_area.assign(flat.elements.size(), 0.0);
  flat.spread.assign(flat.elements.size(), 0.0);
  // Children follow their parent in the flat order, so a backward pass sums uncovered areas upward.
  for (std::size_t k = flat.elements.size(); k-- > 0;) {
    const Element& e = *flat.elements[k];
    if (e.is_leaf()) flat.uncovered_area[k] = e.uncovered * e.area;
    if (e.parent) flat.uncovered_area[e.parent->index] += flat.uncovered_area[k];
  }
  for (std::size_t k = 0; k < flat.elements.size(); ++k)
    if (flat.uncovered_area[k] > 0) flat.spread[k] = flat.elements[k]->area / flat.uncovered_area[k];
  const Scene& scene = hierarchy.scene();
  flat.cluster_form_factors = clusters ? clusters->form_factor_sums() : std::vector<double>(flat.elements.size(), 0.0);
  for (int p = 0; p < hierarchy.patch_count(); ++p) {
    const double rho = max_channel(scene.material_of(scene.patches[p]).reflectance);
    flat.largest_gain = std::max(flat.largest_gain, set_leaf_scales(flat, hierarchy.root(p), 0.0, closed, rho));
  }
  return flat;
}

class GaussSeidelSweeper {
 public:
  GaussSeidelSweeper(const Scene& scene, const FlatHierarchy& flat, int channels, const ClusterTransfer* clusters)
      : scene_(scene), flat_(flat), channels_(channels), clusters_(clusters), radiosity_(flat.elements.size(), Rgb(0.0)),
        gathered_(flat.elements.size(), Rgb(0.0)), cluster_irradiance_(flat.elements.size(), Rgb(0.0)) {}

  // One sweep over all patches; returns the largest change of a leaf's radiosity. Cluster links
  // carry the radiosity of the sweep before (they join far surfaces, whose light changes slowly).
  double sweep() {
    double change = 0;
    if (clusters_ && !clusters_->empty()) cluster_irradiance_ = clusters_->irradiance(radiosity_, channels_);
    for (std::size_t p = 0; p + 1 < flat_.patch_begin.size(); ++p) {
      const Material& m = scene_.materials[scene_.patches[p].material];
      for (std::size_t e = flat_.patch_begin[p]; e < flat_.patch_begin[p + 1]; ++e) {
        const std::size_t begin = flat_.incoming_begin[e], end = flat_.incoming_begin[e + 1];
        if (channels_ == 1) {
          double sum = 0;
          for (std::size_t i = begin; i < end; ++i) sum += flat_.incoming[i].form_factor * radiosity_[flat_.incoming[i].source].r;
          gathered_[e] = Rgb(m.reflectance.r * (sum + cluster_irradiance_[e].r));
        } else {
          Rgb sum = cluster_irradiance_[e];
          for (std::size_t i = begin; i < end; ++i) sum += static_cast<double>(flat_.incoming[i].form_factor) * radiosity_[flat_.incoming[i].source];
          gathered_[e] = m.reflectance * sum;
        }
      }
      const Element& root = *flat_.elements[flat_.patch_begin[p]];
      push_pull(root, Rgb(0.0), m.emission, change);
    }
    return change;
  }
  const std::vector<Rgb>& radiosity() const { return radiosity_; }
  const std::vector<Rgb>& cluster_irradiance() const { return cluster_irradiance_; }

 private:
  // Pushes gathered light down to the leaves, where emission is added, and pulls area-weighted
  // means back up, so every element's radiosity is that of its leaves.
  // Leaves and means are those of the uncovered part: what receives light and what other surfaces see.
  Rgb push_pull(const Element& e, const Rgb& from_above, const Rgb& emission, double& change) {
    const Rgb down = from_above + flat_.spread[e.index] * gathered_[e.index];
    Rgb result(0.0);
    if (e.is_leaf()) {
      result = emission + (flat_.uncovered_area[e.index] > 0 ? flat_.leaf_scale[e.index] * down : Rgb(0.0));
      for (int c = 0; c < channels_; ++c) change = std::max(change, std::abs(result[c] - radiosity_[e.index][c]));
    } else if (flat_.uncovered_area[e.index] > 0) {
      for (const auto& child : e.children)
        result += (flat_.uncovered_area[child->index] / flat_.uncovered_area[e.index]) * push_pull(*child, down, emission, change);
    } else {
      for (const auto& child : e.children) result += (child->area / e.area) * push_pull(*child, down, emission, change);
    }
    radiosity_[e.index] = result;
    return result;
  }

  const Scene& scene_;
  const FlatHierarchy& flat_;
  int channels_;
  const ClusterTransfer* clusters_;
  std::vector<Rgb> radiosity_, gathered_, cluster_irradiance_;
};

}  // namespace

std::size_t index_elements(Hierarchy& hierarchy) {
  int next = 0;
  for (int p = 0; p < hierarchy.patch_count(); ++p)
    for_each_element(hierarchy.root(p), [&](Element& e) { e.index = next++; });
  return static_cast<std::size_t>(next);
}

SolveResult solve_radiosity(Hierarchy& hierarchy, const std::vector<Link>& links, const EffectPlan& plan,
                            const SolverSettings& settings, ProgressObserver* progress, ClusterLinks clusters) {
  const Scene& scene = hierarchy.scene();
  const std::size_t element_count = index_elements(hierarchy);
  std::unique_ptr<ClusterTransfer> transfer;
  if (clusters.tree && clusters.links && !clusters.links->empty())
    transfer = std::make_unique<ClusterTransfer>(hierarchy, *clusters.tree, *clusters.links, element_count);
  const FlatHierarchy flat = flatten(hierarchy, links, plan.closed_environment, transfer.get());
  GaussSeidelSweeper sweeper(scene, flat, plan.channels, transfer.get());
  SolveResult result;
  // Each sweep shrinks the error at least by the largest gain g, so what remains is at most g/(1-g) x the change.
  const double contraction = flat.largest_gain / (1 - flat.largest_gain);
  while (result.iterations < settings.max_iterations) {
    if (progress && progress->cancelled()) throw Interrupted();
    const double change = sweeper.sweep();
    ++result.iterations;
    // Relative to the largest reflected radiosity, not the lamp's: what the receivers show is what must converge.
    double reflected_max = 0;
    for (std::size_t e = 0; e < flat.elements.size(); ++e)
      reflected_max = std::max(reflected_max, max_channel(sweeper.radiosity()[e] - scene.material_of(scene.patches[flat.elements[e]->patch]).emission));
    result.residual = reflected_max > 0 ? change * contraction / reflected_max : 0;
    if (!std::isfinite(result.residual)) throw NumericalError("the solve diverged (non-finite radiosity)");
    if (progress && result.iterations % 8 == 0) {
      // Progress in orders of magnitude of the error bound still to shed.
      const double remaining = std::max(0.0, std::log10(std::max(result.residual, 1e-300) / settings.tol));
      progress->update("solve", result.iterations, result.iterations + remaining * 8);
    }
    if (result.iterations >= 2 && result.residual <= settings.tol) {
      result.converged = true;
      break;
    }
  }
  result.radiosity = sweeper.radiosity();
  result.leaf_scale = flat.leaf_scale;
  result.spread = flat.spread;
  result.cluster_irradiance = sweeper.cluster_irradiance();
  if (plan.channels == 1)
    for (Rgb& b : result.radiosity) b.g = b.b = b.r;
  return result;
}

}  // namespace penumbra

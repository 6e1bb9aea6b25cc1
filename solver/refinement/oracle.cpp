#include "solver/refinement/oracle.h"

#include <fmt/format.h>

#include "solver/errors.h"

namespace penumbra {
namespace {

// CEB (Smits et al. 1994): F^ = <k> Aj, bound (k_max - k_min) Aj.
class ConservativeBound : public RefinementOracle {
 public:
  OracleVerdict judge(const KernelBounds& k) const override {
    return {k.k_mean * k.source_area, (k.k_max - k.k_min) * k.source_area};
  }
  std::string name() const override { return "ceb"; }
};

// TEB (the seed): the middle value F~ = (k_max + k_min)/2 Aj is off by at most half the range.
class TighterBound : public RefinementOracle {
 public:
  OracleVerdict judge(const KernelBounds& k) const override {
    return {0.5 * (k.k_max + k.k_min) * k.source_area, 0.5 * (k.k_max - k.k_min) * k.source_area};
  }
  std::string name() const override { return "teb"; }
};

// CEBW: CEB's estimate, its bound weighted by W-bar so penumbrae refine further.
class ConservativeWeighted : public ConservativeBound {
 public:
  OracleVerdict judge(const KernelBounds& k) const override {
    OracleVerdict v = ConservativeBound::judge(k);
    v.bound *= k.receiver_weight;
    return v;
  }
  bool weighted() const override { return true; }
  std::string name() const override { return "cebw"; }
};

// TEBW: TEB's middle value, its bound weighted by W-bar.
class TighterWeighted : public TighterBound {
 public:
  OracleVerdict judge(const KernelBounds& k) const override {
    OracleVerdict v = TighterBound::judge(k);
    v.bound *= k.receiver_weight;
    return v;
  }
  bool weighted() const override { return true; }
  std::string name() const override { return "tebw"; }
};

// BF (Hanrahan et al. 1991): refine while the light carried, rho_r B_s F, is large; F^ = <k> Aj.
class BrightnessWeighted : public RefinementOracle {
 public:
  OracleVerdict judge(const KernelBounds& k) const override {
    const double f = k.k_mean * k.source_area;
    return {f, k.receiver_reflectance * k.source_brightness * k.k_max * k.source_area};
  }
  bool brightness_driven() const override { return true; }
  std::string name() const override { return "bf"; }
};

}  // namespace

const std::vector<std::string>& oracle_names() {
  static const std::vector<std::string> names{"ceb", "teb", "cebw", "tebw", "bf"};
  return names;
}

std::unique_ptr<RefinementOracle> make_oracle(const std::string& name) {
  if (name == "ceb") return std::make_unique<ConservativeBound>();
  if (name == "teb") return std::make_unique<TighterBound>();
  if (name == "cebw") return std::make_unique<ConservativeWeighted>();
  if (name == "tebw") return std::make_unique<TighterWeighted>();
  if (name == "bf") return std::make_unique<BrightnessWeighted>();
  throw OptionError(fmt::format("unknown oracle '{}' (choose ceb, teb, cebw, tebw or bf)", name));
}

}  // namespace penumbra

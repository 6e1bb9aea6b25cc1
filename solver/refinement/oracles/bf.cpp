// BF, brightness-weighted refinement (Hanrahan et al. 1991): refine while the light a link could
// carry is large,   F^ = <k> Aj,   bound = rho_r B_s k_max Aj   (B_s relative to the brightest emitter).
#include "solver/refinement/oracle.h"

namespace penumbra {
namespace {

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

std::unique_ptr<RefinementOracle> make_bf_oracle() { return std::make_unique<BrightnessWeighted>(); }

}  // namespace penumbra

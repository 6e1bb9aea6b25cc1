// CEB, the conservative error bound (Smits et al. 1994):
//   F^ = <k> Aj,   bound = (k_max - k_min) Aj.
#include "solver/refinement/oracle.h"

namespace penumbra {
namespace {

class ConservativeBound : public RefinementOracle {
 public:
  OracleVerdict judge(const KernelBounds& k) const override {
    return {k.k_mean * k.source_area, (k.k_max - k.k_min) * k.source_area};
  }
  std::string name() const override { return "ceb"; }
};

}  // namespace

std::unique_ptr<RefinementOracle> make_ceb_oracle() { return std::make_unique<ConservativeBound>(); }

}  // namespace penumbra

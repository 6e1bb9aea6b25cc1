// TEB, the seed's tighter error bound: the middle value is off by at most half the kernel's range,
//   F~ = (k_max + k_min)/2 Aj,   bound = (k_max - k_min)/2 Aj.
#include "solver/refinement/oracle.h"

namespace penumbra {
namespace {

class TighterBound : public RefinementOracle {
 public:
  OracleVerdict judge(const KernelBounds& k) const override {
    return {0.5 * (k.k_max + k.k_min) * k.source_area, 0.5 * (k.k_max - k.k_min) * k.source_area};
  }
  std::string name() const override { return "teb"; }
};

}  // namespace

std::unique_ptr<RefinementOracle> make_teb_oracle() { return std::make_unique<TighterBound>(); }

}  // namespace penumbra

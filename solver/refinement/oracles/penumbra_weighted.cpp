// CEBW and TEBW (the seed): the base criterion's estimate, its bound weighted toward penumbrae,
//   bound = W-bar(r) x base bound,   W(x) = T Vx (1 - Vx) + 1,
// W-bar the weight's upper bound over the receiver (refinement.cpp samples it).
#include "solver/refinement/oracle.h"

namespace penumbra {
namespace {

class PenumbraWeighted : public RefinementOracle {
 public:
  PenumbraWeighted(std::unique_ptr<RefinementOracle> base, std::string name)
      : base_(std::move(base)), name_(std::move(name)) {}
  OracleVerdict judge(const KernelBounds& k) const override {
    OracleVerdict v = base_->judge(k);
    v.bound *= k.receiver_weight;
    return v;
  }
  bool weighted() const override { return true; }
  bool brightness_driven() const override { return base_->brightness_driven(); }
  std::string name() const override { return name_; }

 private:
  std::unique_ptr<RefinementOracle> base_;
  std::string name_;
};

}  // namespace

std::unique_ptr<RefinementOracle> make_penumbra_weighted_oracle(std::unique_ptr<RefinementOracle> base, std::string name) {
  return std::make_unique<PenumbraWeighted>(std::move(base), std::move(name));
}

}  // namespace penumbra

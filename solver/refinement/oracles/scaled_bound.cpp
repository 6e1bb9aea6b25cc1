// Criteria that keep a base criterion's estimate and scale its bound:
//   CEBW, TEBW (the seed):  bound = W-bar(r) x base bound,   W(x) = T Vx (1 - Vx) + 1, W-bar the
//                           weight's upper bound over the receiver (refinement.cpp samples it);
//   TEBW-LIGHT:             bound = rho_r x B_s / B_max x TEBW's bound, in units of light, so that a dim
//                           wall-to-wall link costs less effort than one from the lamp (as BF scales CEB's),
//                           B_s the source's radiosity from the last solve (emission alone before the first).
#include "solver/refinement/oracle.h"

namespace penumbra {
namespace {

class ScaledBound : public RefinementOracle {
 public:
  using Scale = double (*)(const KernelBounds&);
  ScaledBound(std::unique_ptr<RefinementOracle> base, std::string name, Scale scale, bool weighted, bool brightness_driven)
      : base_(std::move(base)), name_(std::move(name)), scale_(scale),
        weighted_(weighted || base_->weighted()), brightness_driven_(brightness_driven || base_->brightness_driven()) {}
  OracleVerdict judge(const KernelBounds& k) const override {
    OracleVerdict v = base_->judge(k);
    v.bound *= scale_(k);
    return v;
  }
  bool weighted() const override { return weighted_; }
  bool brightness_driven() const override { return brightness_driven_; }
  std::string name() const override { return name_; }

 private:
  std::unique_ptr<RefinementOracle> base_;
  std::string name_;
  Scale scale_;
  bool weighted_, brightness_driven_;
};

}  // namespace

std::unique_ptr<RefinementOracle> make_penumbra_weighted_oracle(std::unique_ptr<RefinementOracle> base, std::string name) {
  return std::make_unique<ScaledBound>(std::move(base), std::move(name),
                                       [](const KernelBounds& k) { return k.receiver_weight; }, true, false);
}

std::unique_ptr<RefinementOracle> make_light_weighted_oracle(std::unique_ptr<RefinementOracle> base, std::string name) {
  return std::make_unique<ScaledBound>(std::move(base), std::move(name),
                                       [](const KernelBounds& k) { return k.receiver_reflectance * k.source_brightness; },
                                       false, true);
}

}  // namespace penumbra

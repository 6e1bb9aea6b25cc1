// The base criterion with its bound in units of light, so that a dim wall-to-wall link costs less
// effort than one from the lamp (as Hanrahan's BF scales CEB's bound):
//   bound = rho_r x B_s / B_max x base bound,
// with B_s the source's radiosity from the last solve (emission alone before the first).
#include "solver/refinement/oracle.h"

namespace penumbra {
namespace {

class LightWeighted : public RefinementOracle {
 public:
  LightWeighted(std::unique_ptr<RefinementOracle> base, std::string name)
      : base_(std::move(base)), name_(std::move(name)) {}
  OracleVerdict judge(const KernelBounds& k) const override {
    OracleVerdict v = base_->judge(k);
    v.bound *= k.receiver_reflectance * k.source_brightness;
    return v;
  }
  bool weighted() const override { return base_->weighted(); }
  bool brightness_driven() const override { return true; }
  std::string name() const override { return name_; }

 private:
  std::unique_ptr<RefinementOracle> base_;
  std::string name_;
};

}  // namespace

std::unique_ptr<RefinementOracle> make_light_weighted_oracle(std::unique_ptr<RefinementOracle> base, std::string name) {
  return std::make_unique<LightWeighted>(std::move(base), std::move(name));
}

}  // namespace penumbra

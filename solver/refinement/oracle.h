// The refinement criteria: one interface, one small file per criterion under oracles/, created by
// name. Each turns the kernel samples of a link into the form factor it transports and the error
// bound that refinement compares with Feps (shared/seed/NOTES.md, "The four refinement criteria").
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "solver/settings.h"

namespace penumbra {

// What an oracle sees of one direction of a link: receiver r gathering from source s.
struct KernelBounds {
  double k_max = 0;          // largest sampled kernel value
  double k_min = 0;          // smallest (0 with LowerBound::zero)
  double k_mean = 0;         // mean over the samples
  double source_area = 0;    // Aj
  double receiver_weight = 1;     // W-bar(receiver, sources) >= 1; 1 when no penumbra can fall
  double source_brightness = 0;   // the source's radiosity relative to the brightest emitter
  double receiver_reflectance = 0;  // largest channel of the receiver's Kd
};

struct OracleVerdict {
  double form_factor;  // the oracle's own estimate (carried only with Transport::midpoint)
  double bound;        // compared with Feps
};

class RefinementOracle {
 public:
  virtual ~RefinementOracle() = default;
  virtual OracleVerdict judge(const KernelBounds& k) const = 0;
  // Whether the bound reads the visibility weight W (worth tracing rays to emitters for).
  virtual bool weighted() const { return false; }
  // Whether the bound reads the sources' radiosity, so refinement repeats after a solve.
  virtual bool brightness_driven() const { return false; }
  virtual std::string name() const = 0;
};

// One factory per criterion (oracles/<name>.cpp).
std::unique_ptr<RefinementOracle> make_ceb_oracle();
std::unique_ptr<RefinementOracle> make_teb_oracle();
std::unique_ptr<RefinementOracle> make_bf_oracle();
// The base's estimate, its bound multiplied by W-bar so that penumbrae refine further (CEBW, TEBW).
std::unique_ptr<RefinementOracle> make_penumbra_weighted_oracle(std::unique_ptr<RefinementOracle> base, std::string name);
// The base's estimate, its bound in units of light: times the receiver's reflectance and the source's
// relative radiosity, as BF scales CEB's (TEBW-LIGHT).
std::unique_ptr<RefinementOracle> make_light_weighted_oracle(std::unique_ptr<RefinementOracle> base, std::string name);

// By name (oracle_names()); throws OptionError naming the valid choices otherwise.
std::unique_ptr<RefinementOracle> make_refinement_oracle(const std::string& name);
const std::vector<std::string>& oracle_names();

}  // namespace penumbra

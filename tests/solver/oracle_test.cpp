// Each refinement criterion's estimate and bound on hand-computed kernel samples
// (shared/seed/NOTES.md, "The four refinement criteria").
#include <gtest/gtest.h>

#include "solver/errors.h"
#include "solver/refinement/oracle.h"

namespace penumbra {
namespace {

// k_max 4, k_min 1, <k> 2 over a source of area 0.5; W-bar 3; source at half the brightest emitter's
// radiosity; receiver reflectance 0.8.
KernelBounds hand_samples() {
  KernelBounds k;
  k.k_max = 4;
  k.k_min = 1;
  k.k_mean = 2;
  k.source_area = 0.5;
  k.receiver_weight = 3;
  k.source_brightness = 0.5;
  k.receiver_reflectance = 0.8;
  return k;
}

struct Expected {
  const char* name;
  double form_factor;  // the criterion's own estimate
  double bound;
  bool weighted, brightness_driven;
};

TEST(Oracles, EstimateAndBoundOnHandComputedSamples) {
  const Expected cases[] = {
      {"ceb", 2 * 0.5, (4 - 1) * 0.5, false, false},               // <k> A, (k_max - k_min) A
      {"teb", (4 + 1) / 2.0 * 0.5, (4 - 1) / 2.0 * 0.5, false, false},  // middle value, half the range
      {"cebw", 1.0, 3 * 1.5, true, false},                         // CEB's bound times W-bar
      {"tebw", 1.25, 3 * 0.75, true, false},
      {"bf", 1.0, 0.8 * 0.5 * 4 * 0.5, false, true},                // rho B_s k_max A
      {"tebw-light", 1.25, 0.8 * 0.5 * 3 * 0.75, true, true},      // TEBW's bound times rho B_s
  };
  for (const Expected& e : cases) {
    SCOPED_TRACE(e.name);
    const auto oracle = make_refinement_oracle(e.name);
    const OracleVerdict v = oracle->judge(hand_samples());
    EXPECT_DOUBLE_EQ(v.form_factor, e.form_factor);
    EXPECT_DOUBLE_EQ(v.bound, e.bound);
    EXPECT_EQ(oracle->weighted(), e.weighted);
    EXPECT_EQ(oracle->brightness_driven(), e.brightness_driven);
    EXPECT_EQ(oracle->name(), e.name);
  }
}

TEST(Oracles, EveryNameIsMadeAndAnUnknownOneIsAnOptionError) {
  for (const std::string& name : oracle_names()) EXPECT_EQ(make_refinement_oracle(name)->name(), name);
  EXPECT_THROW(make_refinement_oracle("tebx"), OptionError);
}

}  // namespace
}  // namespace penumbra

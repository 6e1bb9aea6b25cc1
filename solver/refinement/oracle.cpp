#include "solver/refinement/oracle.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "solver/errors.h"

namespace penumbra {

const std::vector<std::string>& oracle_names() {
  static const std::vector<std::string> names{"ceb", "teb", "cebw", "tebw", "bf", "tebw-light"};
  return names;
}

std::unique_ptr<RefinementOracle> make_refinement_oracle(const std::string& name) {
  if (name == "ceb") return make_ceb_oracle();
  if (name == "teb") return make_teb_oracle();
  if (name == "cebw") return make_penumbra_weighted_oracle(make_ceb_oracle(), name);
  if (name == "tebw") return make_penumbra_weighted_oracle(make_teb_oracle(), name);
  if (name == "bf") return make_bf_oracle();
  if (name == "tebw-light") return make_light_weighted_oracle(make_penumbra_weighted_oracle(make_teb_oracle(), "tebw"), name);
  throw OptionError(fmt::format("unknown oracle '{}' (choose {})", name, fmt::join(oracle_names(), ", ")));
}

}  // namespace penumbra

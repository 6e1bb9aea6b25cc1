#include "plugin/solver_options.h"

#include <type_traits>

namespace penumbra {
namespace {

// CLI11's name for the kind of value, as --help shows it.
const char* value_kind(const SolverSettingRow& row) {
  return std::visit(
      [](auto member) {
        using Value = std::decay_t<decltype(SolverSettings{}.*member)>;
        if constexpr (std::is_floating_point_v<Value>) return "FLOAT";
        else if constexpr (std::is_integral_v<Value> && std::is_signed_v<Value>) return "INT";
        else if constexpr (std::is_integral_v<Value>) return "UINT";
        else return "TEXT";
      },
      row.member);
}

}  // namespace

void SolverOptions::add_to(CLI::App& command, const std::vector<std::string>& names) {
  if (names.empty())
    for (const SolverSettingRow& row : solver_setting_table()) add_row(command, row);
  for (const std::string& name : names) add_row(command, solver_setting(name));
}

void SolverOptions::add_row(CLI::App& command, const SolverSettingRow& row) {
  std::string& text = text_[row.name];
  text = setting_text(SolverSettings{}, row);
  command.add_option(std::string("--") + row.name, text, row.meaning)->capture_default_str()->type_name(value_kind(row));
}

SolverSettings SolverOptions::settings() const {
  SolverSettings settings;
  for (const auto& [name, text] : text_) set_setting(settings, solver_setting(name), text);
  return settings;
}

}  // namespace penumbra

#include "plugin/data_directory.h"

#include <system_error>

namespace penumbra {
namespace fs = std::filesystem;

fs::path data_directory(const fs::path& executable, const std::string& folder) {
  const fs::path installed = (executable.parent_path() / PENUMBRA_DATA_FROM_BIN / folder).lexically_normal();
  std::error_code ignored;
  if (!fs::exists(installed) && fs::equivalent(executable.parent_path(), PENUMBRA_BUILD_DIR, ignored))
    return fs::path(PENUMBRA_SOURCE_DIR) / folder;
  return installed;
}

fs::path own_executable() { return fs::read_symlink("/proc/self/exe"); }

}  // namespace penumbra

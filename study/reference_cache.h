// Where the study keeps converged references, the slowest runs by far: one CSV per combination of
// everything the reference depends on.
#pragma once

#include <filesystem>
#include <string>

namespace penumbra {

// The given folder, else $XDG_CACHE_HOME/penumbra, else ~/.cache/penumbra, else one in the temporary folder.
std::filesystem::path cache_directory(const std::string& given);

// reference-<hash>.csv: the hash of the penumbra executable's bytes (another solver, another
// reference), the scene's (the OBJ and every MTL beside it) and the settings' text.
std::string cached_reference_name(const std::filesystem::path& penumbra, const std::filesystem::path& scene,
                                  const std::string& settings);

}  // namespace penumbra

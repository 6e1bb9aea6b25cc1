// Where the penumbra executable finds the files it runs beside itself: the study's scripts, the
// Blender add-on and the batch's Blender script.
#pragma once

#include <filesystem>
#include <string>

namespace penumbra {

// FOLDER ("study", "blender_addon", "batch") as installed beside the executable
// (P/bin/../share/penumbra/FOLDER), else, for the executable of the build tree, the sources' FOLDER.
std::filesystem::path data_directory(const std::filesystem::path& executable, const std::string& folder);

// This process's executable (/proc/self/exe).
std::filesystem::path own_executable();

}  // namespace penumbra

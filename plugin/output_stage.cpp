#include "plugin/output_stage.h"

#include <unistd.h>

#include <system_error>

#include "solver/errors.h"

namespace penumbra {
namespace fs = std::filesystem;

OutputStage::OutputStage(fs::path outdir) : outdir_(std::move(outdir)) {
  if (outdir_.filename().empty()) outdir_ = outdir_.parent_path();
  const fs::path parent = outdir_.has_parent_path() ? outdir_.parent_path() : fs::path(".");
  std::error_code error;
  fs::create_directories(parent, error);
  if (error) throw OutputError("cannot create " + parent.string() + ": " + error.message());
  if (fs::exists(outdir_) && !fs::is_directory(outdir_))
    throw OutputError(outdir_.string() + " exists and is not a directory");
  staging_ = parent / ("." + outdir_.filename().string() + ".partial-" + std::to_string(getpid()));
  fs::remove_all(staging_, error);
  fs::create_directory(staging_, error);
  if (error) throw OutputError("cannot create " + staging_.string() + ": " + error.message());
}

OutputStage::~OutputStage() {
  if (committed_) return;
  std::error_code ignored;
  fs::remove_all(staging_, ignored);
}

void OutputStage::commit() {
  std::error_code error;
  fs::path previous;
  if (fs::exists(outdir_)) {
    previous = staging_.parent_path() / ("." + outdir_.filename().string() + ".previous-" + std::to_string(getpid()));
    fs::remove_all(previous, error);
    fs::rename(outdir_, previous, error);
    if (error) throw OutputError("cannot move the previous " + outdir_.string() + " aside: " + error.message());
  }
  fs::rename(staging_, outdir_, error);
  if (error) {
    std::error_code ignored;
    if (!previous.empty()) fs::rename(previous, outdir_, ignored);
    throw OutputError("cannot move the results into " + outdir_.string() + ": " + error.message());
  }
  committed_ = true;
  if (!previous.empty()) fs::remove_all(previous, error);
}

}  // namespace penumbra

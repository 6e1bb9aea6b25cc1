// Results are written into a staging directory beside OUTDIR and moved into place only when every
// file is complete, so a failed or interrupted run leaves an earlier OUTDIR exactly as it was.
#pragma once

#include <filesystem>

namespace penumbra {

class OutputStage {
 public:
  explicit OutputStage(std::filesystem::path outdir);
  ~OutputStage();  // removes the staging directory unless committed
  OutputStage(const OutputStage&) = delete;
  OutputStage& operator=(const OutputStage&) = delete;

  const std::filesystem::path& dir() const { return staging_; }
  // Replaces OUTDIR by the staging directory (the old one is removed only after the swap).
  void commit();

 private:
  std::filesystem::path outdir_, staging_;
  bool committed_ = false;
};

}  // namespace penumbra

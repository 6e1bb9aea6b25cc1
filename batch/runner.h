// Bakes the scenes of a manifest, N at a time, each as a child process (`penumbra bake`, or Blender
// with the add-on for a .blend), so that one scene's crash or failure leaves the others baking.
// A scene whose stamp (OUTPUT/NAME/batch-stamp.json) holds the fingerprint of its inputs today and
// whose outputs all exist is skipped; after a successful bake the stamp is written atomically.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "batch/manifest.h"

namespace penumbra {

struct BatchTools {
  std::filesystem::path penumbra;        // bakes an OBJ: `penumbra bake`
  std::filesystem::path blender;         // bakes a .blend, with blender_script and the add-on
  std::filesystem::path blender_script;  // batch/blender_bake.py
  std::filesystem::path addon;           // the add-on's folder (blender_addon/)
  std::string version;                   // penumbra's, part of every fingerprint
};

struct RunOptions {
  int jobs = 1;        // bakes at a time
  int threads = 0;     // --threads of a bake whose settings give none
  bool force = false;  // rebake scenes whose stamps match
};

struct SceneResult {
  ManifestScene scene;
  std::string status;                // "baked", "skipped" or "failed"
  double seconds = 0;                // the bake's wall time; 0 when skipped
  int exit_code = 0;                 // the child's exit status
  std::string message;               // why it failed: the child's last error line
  std::vector<std::string> outputs;  // files written, relative to OUTPUT
  nlohmann::json figures;            // links, residual and the other counts of stats.json
  std::string log;                   // the child's output, relative to OUTPUT
};

class BatchObserver {
 public:
  virtual ~BatchObserver() = default;
  // A scene is done (baked, skipped or failed); `done` of `total` are.
  virtual void finished(const SceneResult& result, std::size_t done, std::size_t total) = 0;
  virtual bool cancelled() const = 0;
};

// Writes a file under a temporary name beside it, then renames it into place: a reader sees the
// whole file or none. Throws OutputError.
void write_atomically(const std::filesystem::path& file, const std::string& text);

// The baked .blend of a .blend scene: NAME.baked.blend beside the original.
std::filesystem::path baked_blend(const ManifestScene& scene);

// Results in the order of `scenes`. Throws Interrupted once every child has stopped when the observer
// cancels; OutputError when OUTPUT cannot be made.
std::vector<SceneResult> run_batch(const Manifest& manifest, const std::vector<ManifestScene>& scenes,
                                   const BatchTools& tools, const RunOptions& options, BatchObserver& observer);

}  // namespace penumbra

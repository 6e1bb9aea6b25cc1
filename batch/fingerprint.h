// What a scene's bake depends on, as one digest: a scene is rebaked only when it changes.
// The digest is FNV-1a 64 (offset basis 0xcbf29ce484222325, prime 0x100000001b3, over bytes), written
// as 16 lowercase hex digits, of a text naming the penumbra version, the resolved settings (as
// compact JSON with sorted keys, without "threads": results are the same bits for any count) and,
// under its role, the digest of every input file: the OBJ and each MTL it names (or the .blend), and
// the files settings name (camera, probe).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>

#include "batch/manifest.h"

namespace penumbra {

class Fnv1a64 {
 public:
  void add(std::string_view bytes);
  std::uint64_t value() const { return state_; }
  std::string hex() const;

 private:
  std::uint64_t state_ = 0xcbf29ce484222325ULL;
};

// The digest of a file's bytes, or "missing" when it cannot be read.
std::string file_digest(const std::filesystem::path& file);

struct Fingerprint {
  std::string digest;
  std::map<std::string, std::string> inputs;  // each input file, relative to the manifest's folder: its digest
};

Fingerprint scene_fingerprint(const ManifestScene& scene, const std::filesystem::path& manifest_folder,
                              const std::string& penumbra_version);

}  // namespace penumbra

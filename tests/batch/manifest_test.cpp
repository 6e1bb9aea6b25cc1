// The batch's pure parts: the FNV-1a digest against its published test vectors, the shard split,
// and what a manifest resolves to or is rejected for.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "batch/fingerprint.h"
#include "batch/manifest.h"
#include "solver/errors.h"

namespace penumbra {
namespace {

namespace fs = std::filesystem;

const std::vector<SettingSpec> settings{{"eps", SettingKind::value}, {"oracle", SettingKind::value}, {"threads", SettingKind::value},
                                        {"vertex_colors", SettingKind::flag}, {"pov", SettingKind::flag},
                                        {"camera", SettingKind::file}};

class ManifestFile : public ::testing::Test {
 protected:
  void SetUp() override {
    folder_ = fs::temp_directory_path() / ("penumbra_manifest_test_" + std::to_string(getpid()));
    fs::create_directories(folder_);
  }
  void TearDown() override { fs::remove_all(folder_); }

  fs::path write(const std::string& text) {
    const fs::path file = folder_ / "manifest.json";
    std::ofstream(file) << text;
    return file;
  }

  std::string error_of(const std::string& text) {
    try {
      read_manifest(write(text), settings);
    } catch (const InputError& e) {
      return e.what();
    }
    return "accepted";
  }

  fs::path folder_;
};

TEST(Fnv1a64, PublishedTestVectors) {
  const auto digest = [](const std::string& text) {
    Fnv1a64 hash;
    hash.add(text);
    return hash.hex();
  };
  EXPECT_EQ(digest(""), "cbf29ce484222325");
  EXPECT_EQ(digest("a"), "af63dc4c8601ec8c");
  EXPECT_EQ(digest("foobar"), "85944171f73967e8");
}

TEST(Shard, ParsesZeroBasedAndRejectsOutOfRange) {
  const Shard shard = parse_shard("2/3");
  EXPECT_EQ(shard.index, 2);
  EXPECT_EQ(shard.count, 3);
  for (const char* bad : {"3/3", "-1/3", "0/0", "1", "a/b", "1/2/3", "/2", "1/"}) EXPECT_THROW(parse_shard(bad), OptionError) << bad;
}

TEST(Shard, SceneKGoesToShardKModN) {
  std::vector<ManifestScene> scenes(7);
  for (std::size_t k = 0; k < scenes.size(); ++k) scenes[k].index = k;
  std::vector<std::size_t> seen;
  for (int i = 0; i < 3; ++i)
    for (const ManifestScene& scene : shard_scenes(scenes, Shard{i, 3})) {
      EXPECT_EQ(scene.index % 3, static_cast<std::size_t>(i));
      seen.push_back(scene.index);
    }
  std::sort(seen.begin(), seen.end());
  EXPECT_EQ(seen, (std::vector<std::size_t>{0, 1, 2, 3, 4, 5, 6}));
}

TEST_F(ManifestFile, SettingsAreTheDefaultsOverlaidAndPathsAreTheManifestFolders) {
  const Manifest m = read_manifest(write(R"({"output": "out", "defaults": {"eps": 0.05, "vertex_colors": true},
    "scenes": [{"name": "a", "scene": "scenes/a.obj", "settings": {"eps": 0.1, "camera": "cam.json"}},
               {"name": "b", "scene": "b.blend"}]})"),
                                   settings);
  EXPECT_EQ(m.output, folder_ / "out");
  ASSERT_EQ(m.scenes.size(), 2u);
  EXPECT_EQ(m.scenes[0].scene, folder_ / "scenes" / "a.obj");
  EXPECT_EQ(m.scenes[0].settings["eps"], 0.1);
  EXPECT_EQ(m.scenes[0].settings["vertex_colors"], true);
  EXPECT_EQ(m.scenes[0].settings["camera"], (folder_ / "cam.json").string());
  EXPECT_EQ(m.scenes[0].file_settings, std::vector<std::string>{"camera"});
  EXPECT_EQ(m.scenes[1].kind, SceneKind::blend);
  EXPECT_EQ(m.scenes[1].settings["eps"], 0.05);
  EXPECT_EQ(m.scenes[1].index, 1u);
}

TEST_F(ManifestFile, RejectionsNameTheFileTheSceneAndTheKey) {
  const std::string file = (folder_ / "manifest.json").string();
  EXPECT_EQ(error_of("{\"output\": \"o\",\n\"scenes\": [\n{\"name\" \"a\"}]}").rfind(file + ":3: not JSON", 0), 0u);
  EXPECT_NE(error_of(R"({"output": "o", "scenes": [{"name": "a", "scene": "a.obj", "settings": {"epss": 1}}]})")
                .find(file + ": scene 'a': unknown setting 'epss'"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"output": "o", "defaults": {"pov": 1}, "scenes": [{"name": "a", "scene": "a.obj"}]})")
                .find("\"defaults\": setting 'pov' takes true or false"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"output": "o", "scenes": [{"name": "a", "scene": "a.blend", "settings": {"pov": true}}]})")
                .find("scene 'a': a .blend is baked by the Blender add-on, which has no setting 'pov'"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"output": "o", "scenes": [{"name": "a", "scene": "a.obj"}, {"name": "a", "scene": "b.obj"}]})")
                .find("two scenes are named 'a'"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"output": "o", "scenes": [{"name": "../a", "scene": "a.obj"}]})").find("is a folder name"), std::string::npos);
  EXPECT_NE(error_of(R"({"output": "o", "scenes": [{"name": "summary.json", "scene": "a.obj"}]})").find("where the summaries go"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"output": "o", "scenes": [{"name": "a", "scene": "a.fbx"}]})").find("neither .obj nor .blend"), std::string::npos);
  EXPECT_NE(error_of(R"({"outputs": "o", "scenes": []})").find("unknown key 'outputs'"), std::string::npos);
}

TEST_F(ManifestFile, TheFingerprintFollowsContentNotPlaceNorThreads) {
  std::ofstream(folder_ / "a.obj") << "mtllib a.mtl\nv 0 0 0\n";
  std::ofstream(folder_ / "a.mtl") << "newmtl m\nKd 0.5 0.5 0.5\n";
  const auto digest = [&](const std::string& settings_json) {
    const Manifest m = read_manifest(
        write(R"({"output": "o", "scenes": [{"name": "a", "scene": "a.obj", "settings": )" + settings_json + "}]}"), settings);
    return scene_fingerprint(m.scenes[0], folder_, "0.1.0");
  };
  const Fingerprint first = digest("{}");
  EXPECT_EQ(first.inputs.size(), 2u);
  EXPECT_EQ(first.inputs.at("a.mtl"), file_digest(folder_ / "a.mtl"));
  EXPECT_EQ(digest(R"({"threads": 3})").digest, first.digest);
  EXPECT_NE(digest(R"({"eps": 0.2})").digest, first.digest);
  std::ofstream(folder_ / "a.mtl") << "newmtl m\nKd 0.4 0.5 0.5\n";
  EXPECT_NE(digest("{}").digest, first.digest);
}

}  // namespace
}  // namespace penumbra

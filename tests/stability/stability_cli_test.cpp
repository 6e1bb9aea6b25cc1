// The command line under bad input, interruption and budgets: exit codes from plugin/main.cpp, one
// error line naming file and line, outputs that are finite and deterministic, and an earlier OUTDIR
// that no failed run can damage.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "solver/settings.h"
#include "tests/stability/stability_support.h"

namespace penumbra::stability {
namespace {

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

const std::string kLampMtl = "newmtl lamp\nKd 0 0 0\nKe 1 1 1\nnewmtl grey\nKd 0.5 0.5 0.5\n";
// A floor and a lamp above it: the smallest scene that bakes.
const std::string kGoodObj =
    "mtllib scene.mtl\n"
    "v 0 0 0\nv 0 0 1\nv 1 0 1\nv 1 0 0\n"
    "v 0 1 0\nv 1 1 0\nv 1 1 1\nv 0 1 1\n"
    "usemtl grey\nf 1 2 3 4\n"
    "usemtl lamp\nf 5 6 7 8\n";

// The error lines of a run: "penumbra: error: ..." in plain mode (the rest is progress).
std::vector<std::string> error_lines(const std::string& err) {
  std::vector<std::string> out;
  for (const std::string& line : lines_of(err))
    if (contains(line, "error")) out.push_back(line);
  return out;
}

class BadInput : public ::testing::Test {
 protected:
  // Bakes OBJ text (and the lamp MTL beside it) and expects `code` with one error line containing `where`.
  void expect_failure(const std::string& obj, int code, const std::string& where, const std::string& mtl = kLampMtl) {
    dir_.write("scene.mtl", mtl);
    const fs::path scene = dir_.write("scene.obj", obj);
    expect_run_failure(quoted(scene), code, where);
  }
  // Returns the one error line (empty when there was not exactly one).
  std::string expect_run_failure(const std::string& scene_and_options, int code, const std::string& where) {
    const CommandResult r =
        run_cli("bake " + scene_and_options + " -o " + quoted(dir_.path() / "out") + " --progress plain", dir_.path());
    EXPECT_EQ(r.exit_code, code) << r.err;
    EXPECT_FALSE(fs::exists(dir_.path() / "out"));
    const std::vector<std::string> errors = error_lines(r.err);
    EXPECT_EQ(errors.size(), 1u) << r.err;
    if (errors.size() != 1) return "";
    EXPECT_TRUE(contains(errors[0], "penumbra: error: ")) << errors[0];
    EXPECT_TRUE(contains(errors[0], where)) << "expected '" << where << "' in: " << errors[0];
    return errors[0];
  }
  std::string scene_path() const { return (dir_.path() / "scene.obj").string(); }

  TempDir dir_;
};

TEST_F(BadInput, MissingFile) {
  const fs::path missing = dir_.path() / "missing.obj";
  expect_run_failure(quoted(missing), 3, missing.string() + ": ");
}

// chmod 000 does not stop root, so a directory given as the scene stands in for an unreadable file.
TEST_F(BadInput, UnreadableFile) {
  const fs::path scene = dir_.write("scene.obj", kGoodObj);
  dir_.write("scene.mtl", kLampMtl);
  if (geteuid() != 0) {
    fs::permissions(scene, fs::perms::none);
    expect_run_failure(quoted(scene), 3, scene.string() + ": ");
    fs::permissions(scene, fs::perms::owner_all);
  }
  const fs::path directory = dir_.path() / "a_directory.obj";
  fs::create_directories(directory);
  expect_run_failure(quoted(directory), 3, directory.string() + ": ");
}

TEST_F(BadInput, MalformedObjLine) {
  expect_failure("mtllib scene.mtl\nv 0 0 0\nv 1 0 zero\nv 0 0 1\nf 1 2 3\n", 3, scene_path() + ":3: ");
}

TEST_F(BadInput, FaceIndexOutOfRange) {
  expect_failure("mtllib scene.mtl\nv 0 0 0\nv 1 0 0\nv 0 0 1\nusemtl lamp\nf 1 2 9\n", 3, scene_path() + ":6: ");
}

TEST_F(BadInput, NanCoordinate) {
  expect_failure("mtllib scene.mtl\nv 0 0 0\nv nan 0 0\nv 0 0 1\nusemtl lamp\nf 1 2 3\n", 3, scene_path() + ":3: ");
}

TEST_F(BadInput, ReflectanceOfOneOrMore) {
  expect_failure(kGoodObj, 3, (dir_.path() / "scene.mtl").string() + ":4: ",
                 "newmtl lamp\nKd 0 0 0\nKe 1 1 1\nnewmtl grey\nKd 1 0.5 0.5\n");
}

TEST_F(BadInput, NegativeEmission) {
  expect_failure(kGoodObj, 3, (dir_.path() / "scene.mtl").string() + ":1: ",
                 "newmtl lamp\nKd 0 0 0\nKe 1 -1 1\nnewmtl grey\nKd 0.5 0.5 0.5\n");
}

TEST_F(BadInput, NoEmitter) {
  expect_failure(kGoodObj, 4, "nothing to bake", "newmtl lamp\nKd 0.5 0.5 0.5\nnewmtl grey\nKd 0.5 0.5 0.5\n");
}

TEST_F(BadInput, EmptyScene) { expect_failure("# nothing here\n", 4, "nothing to bake"); }

// A missing MTL is not fatal: the default material replaces it, with a warning naming the line
// (the lamp here comes from a second library that is present).
TEST_F(BadInput, MissingMtlWarnsAndBakesWithDefaults) {
  dir_.write("scene.mtl", kLampMtl);
  const fs::path scene = dir_.write("scene.obj", "mtllib absent.mtl\n" + kGoodObj);
  const CommandResult r = run_cli("bake " + quoted(scene) + " -o " + quoted(dir_.path() / "out") + " --progress plain",
                                  dir_.path());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "warning: " + scene.string() + ":1: ")) << r.err;
  EXPECT_TRUE(contains(r.err, "absent.mtl")) << r.err;
  EXPECT_TRUE(error_lines(r.err).empty()) << r.err;
  EXPECT_TRUE(fs::exists(dir_.path() / "out" / "stats.json"));
}

// When the missing MTL is why nothing emits, the one error line says so, at the mtllib line.
TEST_F(BadInput, MissingMtlThatLeavesNoEmitterIsNamedInTheError) {
  const std::string obj = "mtllib absent.mtl\nusemtl lamp\nv 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n";
  const fs::path scene = dir_.write("scene.obj", obj);
  const std::string error = expect_run_failure(quoted(scene), 4, scene.string() + ":1: ");
  EXPECT_TRUE(contains(error, "nothing to bake") && contains(error, "'absent.mtl' was not found")) << error;
}

TEST_F(BadInput, BadOptions) {
  const fs::path scene = dir_.write("scene.obj", kGoodObj);
  dir_.write("scene.mtl", kLampMtl);
  const std::vector<std::pair<std::string, std::string>> options_and_messages = {
      {"--no-such-option", "--no-such-option"}, {"--eps -1", "--eps -1"}, {"--samples 0", "--samples 0"},
      {"--oracle xyz", "'xyz'"},
      {"--memory-budget 32", "--memory-budget 32 must be 0 (automatic) or at least 33 MiB"}};
  for (const auto& [option, message] : options_and_messages) {
    SCOPED_TRACE(option);
    expect_run_failure(quoted(scene) + " " + option, 2, message);
  }
}

// --- Outputs ---------------------------------------------------------------------------------------

struct PlyMesh {
  std::vector<float> vertex_values;  // x y z r g b per vertex
  std::size_t faces = 0;
};

// Reads Penumbra's binary PLY: 9 vertex properties (6 float, 3 uchar), faces as uchar-int lists.
PlyMesh read_ply(const fs::path& file) {
  const std::string bytes = read_text(file);
  const std::size_t end = bytes.find("end_header\n");
  EXPECT_NE(end, std::string::npos);
  std::istringstream header(bytes.substr(0, end));
  std::size_t vertices = 0;
  PlyMesh mesh;
  for (std::string line; std::getline(header, line);) {
    if (line.rfind("element vertex ", 0) == 0) vertices = std::stoul(line.substr(15));
    if (line.rfind("element face ", 0) == 0) mesh.faces = std::stoul(line.substr(13));
  }
  const char* p = bytes.data() + end + 11;
  for (std::size_t v = 0; v < vertices; ++v, p += 27) {
    for (int k = 0; k < 6; ++k) {
      float value;
      std::memcpy(&value, p + 4 * k, 4);
      mesh.vertex_values.push_back(value);
    }
  }
  EXPECT_LE(static_cast<std::size_t>(p - bytes.data()) + mesh.faces * 13, bytes.size());
  return mesh;
}

fs::path write_cornell_probes(const TempDir& dir) {
  return dir.write("probes.csv",
                   "x,y,z,nx,ny,nz\n"
                   "278,0,280,0,1,0\n"
                   "100,0,500,0,1,0\n"
                   "278,548.8,100,0,-1,0\n"
                   "0.01,274,280,1,0,0\n"
                   "278,274,559.19,0,0,-1\n");
}

std::string cornell_bake(const fs::path& outdir, const std::string& options, const fs::path& probes) {
  return "bake " + quoted(example("cornell")) + " -o " + quoted(outdir) + " --eps 0.05 --vertex-colors --probe " +
         quoted(probes) + " --lightmaps --lightmap-res 32 --progress plain " + options;
}

nlohmann::json objects_of(const fs::path& stats) { return nlohmann::json::parse(read_text(stats)).at("objects"); }

// The same bake twice, and on 1 and 2 threads: the same objects' radiosity and the same mesh, probe and
// lightmap bytes (--threads bounds the rasteriser's texel gathering too). Every number written (mesh
// vertices and radiosity, probes) is finite.
TEST(Outputs, DeterministicAcrossRunsAndThreadsAndFinite) {
  const TempDir dir;
  const fs::path probes = write_cornell_probes(dir);
  const fs::path a = dir.path() / "a", b = dir.path() / "b", c = dir.path() / "c";
  ASSERT_EQ(run_cli(cornell_bake(a, "--threads 2", probes), dir.path()).exit_code, 0);
  ASSERT_EQ(run_cli(cornell_bake(b, "--threads 2", probes), dir.path()).exit_code, 0);
  ASSERT_EQ(run_cli(cornell_bake(c, "--threads 1", probes), dir.path()).exit_code, 0);
  for (const fs::path& other : {b, c}) {
    EXPECT_EQ(objects_of(a / "stats.json"), objects_of(other / "stats.json")) << other;
    EXPECT_TRUE(read_text(a / "mesh.ply") == read_text(other / "mesh.ply")) << other << "/mesh.ply differs";
    EXPECT_TRUE(read_text(a / "probe.csv") == read_text(other / "probe.csv")) << other << "/probe.csv differs";
    std::size_t lightmaps = 0;
    for (const auto& entry : fs::directory_iterator(a / "lightmaps")) {
      ++lightmaps;
      const fs::path same = other / "lightmaps" / entry.path().filename();
      EXPECT_TRUE(read_text(entry.path()) == read_text(same)) << same << " differs";
    }
    EXPECT_GT(lightmaps, 0u);
  }

  const PlyMesh mesh = read_ply(a / "mesh.ply");
  ASSERT_GT(mesh.vertex_values.size(), 0u);
  EXPECT_GT(mesh.faces, 0u);
  for (std::size_t i = 0; i < mesh.vertex_values.size(); ++i) {
    ASSERT_TRUE(std::isfinite(mesh.vertex_values[i])) << "mesh.ply value " << i;
    if (i % 6 >= 3) {
      ASSERT_GE(mesh.vertex_values[i], 0.f) << "mesh.ply radiosity " << i;
    }
  }
  const std::vector<std::string> rows = lines_of(read_text(a / "probe.csv"));
  ASSERT_EQ(rows.size(), 6u);
  for (std::size_t r = 1; r < rows.size(); ++r) {
    std::istringstream fields(rows[r]);
    int count = 0;
    for (std::string field; std::getline(fields, field, ',');) {
      ++count;
      EXPECT_TRUE(std::isfinite(std::stod(field))) << rows[r];
    }
    EXPECT_EQ(count, 6) << rows[r];
  }
  for (const auto& object : objects_of(a / "stats.json"))
    for (const auto& channel : object.at("mean_radiosity")) EXPECT_TRUE(std::isfinite(channel.get<double>()));
}

// --- Nothing lost ------------------------------------------------------------------------------------

std::vector<std::pair<std::string, std::string>> snapshot(const fs::path& dir) {
  std::vector<std::pair<std::string, std::string>> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    if (entry.is_regular_file()) files.emplace_back(fs::relative(entry.path(), dir).string(), read_text(entry.path()));
  std::sort(files.begin(), files.end());
  return files;
}

bool staging_left(const fs::path& parent) {
  for (const auto& entry : fs::directory_iterator(parent))
    if (contains(entry.path().filename().string(), ".partial-")) return true;
  return false;
}

// A failed bake (bad scene) and an interrupted one (SIGINT mid-refinement) leave the previous OUTDIR
// byte for byte as it was and no staging directory behind; the interrupt exits with 130.
TEST(NothingLost, FailedAndInterruptedBakesKeepThePreviousOutput) {
  const TempDir dir;
  const fs::path out = dir.path() / "out";
  dir.write("scene.mtl", kLampMtl);
  const fs::path good = dir.write("scene.obj", kGoodObj);
  ASSERT_EQ(run_cli("bake " + quoted(good) + " -o " + quoted(out) + " --vertex-colors", dir.path()).exit_code, 0);
  const auto before = snapshot(out);
  ASSERT_FALSE(before.empty());

  const fs::path bad = dir.write("bad.obj", "v 0 0 0\nf 1 2 3\n");
  EXPECT_EQ(run_cli("bake " + quoted(bad) + " -o " + quoted(out), dir.path()).exit_code, 3);
  EXPECT_EQ(snapshot(out), before);
  EXPECT_FALSE(staging_left(dir.path()));

  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);
    dup2(devnull, STDOUT_FILENO);
    dup2(devnull, STDERR_FILENO);
    const std::string scene = example("cornell").string(), outdir = out.string();
    execl(PENUMBRA_CLI, PENUMBRA_CLI, "bake", scene.c_str(), "-o", outdir.c_str(), "--eps", "0.002", "--progress",
          "plain", static_cast<char*>(nullptr));
    _exit(127);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  kill(child, SIGINT);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  EXPECT_EQ(snapshot(out), before);
  EXPECT_FALSE(staging_left(dir.path()));
}

// --- Budgets -----------------------------------------------------------------------------------------

// A link budget is met by coarsening, with a warning; the results stay finite.
TEST(Budgets, MaxLinksCoarsensWithAWarning) {
  const TempDir dir;
  const fs::path out = dir.path() / "out";
  const CommandResult r = run_cli("bake " + quoted(example("cornell")) + " -o " + quoted(out) +
                                      " --max-links 2000 --progress plain",
                                  dir.path(), 60);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "warning: ")) << r.err;
  const nlohmann::json stats = nlohmann::json::parse(read_text(out / "stats.json"));
  EXPECT_LE(stats.at("links").get<std::size_t>(), 2000u);
  EXPECT_FALSE(stats.at("warnings").empty());
  for (const auto& object : stats.at("objects"))
    for (const auto& channel : object.at("mean_radiosity")) EXPECT_TRUE(std::isfinite(channel.get<double>()));
  const PlyMesh mesh = read_ply(out / "mesh.ply");
  for (const float value : mesh.vertex_values) ASSERT_TRUE(std::isfinite(value));
}

// A memory budget below what the Cornell box needs at the defaults (a peak of 60 MiB on 24 Dec) is met
// the same way, and stats.json records the budget given and the process's peak resident memory.
TEST(Budgets, MemoryBudgetCoarsensWithAWarning) {
  const TempDir dir;
  const fs::path out = dir.path() / "out";
  const CommandResult r = run_cli("bake " + quoted(example("cornell")) + " -o " + quoted(out) +
                                      " --memory-budget 50 --progress plain",
                                  dir.path(), 120);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "warning: link or memory budget reached: refining again coarser")) << r.err;
  const nlohmann::json stats = nlohmann::json::parse(read_text(out / "stats.json"));
  EXPECT_EQ(stats.at("settings").at("memory-budget").get<std::size_t>(), 50u);
  EXPECT_GT(stats.at("eps").get<double>(), SolverSettings{}.eps);  // coarser than the default Feps
  EXPECT_GT(stats.at("peak_memory_mib").get<double>(), 1.0);
  const PlyMesh mesh = read_ply(out / "mesh.ply");
  for (const float value : mesh.vertex_values) ASSERT_TRUE(std::isfinite(value));
}

// A budget that not even the unsubdivided patches fit stops the bake with exit code 7, naming the
// option and what does not fit (room938's 938 patches and their roots need 4.1 MiB beside the process's
// 32 MiB, its 149,526 facing pairs with their links 32 MiB more), and writes nothing.
TEST(Budgets, MemoryBudgetBelowTheUnsubdividedSceneStopsWithExitCode7) {
  const TempDir dir;
  const fs::path out = dir.path() / "out";
  // Without clusters every facing pair is listed: 40 MiB cannot hold room938's (with clusters it bakes).
  struct Case {
    const char* budget;
    const char* what;
    const char* options;
  };
  for (const auto& [budget, what, options] : {Case{"34", "the scene's 938 patches alone need 37 MiB", ""},
                                               Case{"40", "938 patches make more than ", " --clusters off"}}) {
    const CommandResult r = run_cli("bake " + quoted(example("room938")) + " -o " + quoted(out) + " --memory-budget " +
                                        budget + options + " --progress plain",
                                    dir.path(), 60);
    EXPECT_EQ(r.exit_code, 7) << r.err;
    EXPECT_TRUE(contains(r.err, what)) << r.err;
    EXPECT_TRUE(contains(r.err, std::string("memory budget of ") + budget + " MiB (--memory-budget)")) << r.err;
    EXPECT_FALSE(fs::exists(out));
  }
}

}  // namespace
}  // namespace penumbra::stability

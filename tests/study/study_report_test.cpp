// The study's report arithmetic against values worked out by hand, and the converged reference's
// cache: keyed by everything the reference depends on.
#include "study/study_report.h"

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "study/reference_cache.h"

namespace penumbra {
namespace {
namespace fs = std::filesystem;

StudyRun timed(double seconds, double rms) {
  StudyRun r = StudyRun::penumbra("ceb", 0.01, 45);
  r.process = seconds;
  r.errors.rms = rms;
  return r;
}

TEST(SecondsToReach, InterpolatesLogLogBetweenTheRunsEitherSide) {
  const StudyRun slow = timed(4, 0.01), fast = timed(1, 0.1);
  // Halfway in log error between 0.1 and 0.01 is halfway in log time between 1 s and 4 s: 2 s.
  EXPECT_NEAR(seconds_to_reach({&slow, &fast}, std::sqrt(0.1 * 0.01)), 2.0, 1e-12);
  EXPECT_NEAR(seconds_to_reach({&slow, &fast}, 0.01), 4.0, 1e-12);
}

TEST(SecondsToReach, TheFastestRunWhenItAlreadyReachesTheTarget) {
  const StudyRun slow = timed(4, 0.001), fast = timed(1, 0.01);
  EXPECT_EQ(seconds_to_reach({&slow, &fast}, 0.05), 1.0);
}

TEST(SecondsToReach, NegativeWhenNoRunReachesTheTarget) {
  const StudyRun slow = timed(4, 0.01), fast = timed(1, 0.1);
  EXPECT_LT(seconds_to_reach({&slow, &fast}, 0.001), 0);
}

TEST(StudyRun, LabelsNameWhatTheRunVaried) {
  EXPECT_EQ(StudyRun::penumbra("tebw", 0.005, 35).label(), "tebw T=35 Feps=0.005");
  EXPECT_EQ(StudyRun::penumbra("ceb", 0.02, 45).label(), "ceb Feps=0.02");
  EXPECT_EQ(StudyRun::cycles(64).label(), "Cycles 64 spp");
  EXPECT_EQ(StudyRun::penumbra("tebw", 0.005, 35).curve_name(), "tebw T=35");
  EXPECT_EQ(StudyRun::penumbra("teb", 0.005, 35).curve_name(), "teb");
  EXPECT_EQ(StudyRun::cycles(64).curve_name(), "Cycles");
}

void write(const fs::path& file, const std::string& text) { std::ofstream(file) << text; }

TEST(ReferenceCache, KeyedByTheSceneItsMaterialsTheExecutableAndTheSettings) {
  const fs::path dir = fs::temp_directory_path() / ("penumbra-cache-test-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  write(dir / "scene.obj", "mtllib scene.mtl\n");
  write(dir / "scene.mtl", "newmtl a\nKd 0.5 0.5 0.5\n");
  write(dir / "penumbra", "one solver");
  const std::string name = cached_reference_name(dir / "penumbra", dir / "scene.obj", "|floor|64");
  EXPECT_EQ(cached_reference_name(dir / "penumbra", dir / "scene.obj", "|floor|64"), name);
  EXPECT_EQ(name.rfind("reference-", 0), 0u);
  EXPECT_NE(cached_reference_name(dir / "penumbra", dir / "scene.obj", "|floor|32"), name);
  write(dir / "scene.mtl", "newmtl a\nKd 0.6 0.5 0.5\n");
  const std::string other_material = cached_reference_name(dir / "penumbra", dir / "scene.obj", "|floor|64");
  EXPECT_NE(other_material, name);
  write(dir / "penumbra", "another solver");
  EXPECT_NE(cached_reference_name(dir / "penumbra", dir / "scene.obj", "|floor|64"), other_material);
  fs::remove_all(dir);
}

TEST(ReferenceCache, AGivenFolderElseXdgCacheHome) {
  EXPECT_EQ(cache_directory("/some/where"), fs::path("/some/where"));
  ::setenv("XDG_CACHE_HOME", "/xdg/cache", 1);
  EXPECT_EQ(cache_directory(""), fs::path("/xdg/cache/penumbra"));
}

}  // namespace
}  // namespace penumbra

#include "plugin/bench_command.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <tbb/combinable.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include "solver/errors.h"
#include "solver/hierarchy/element_tree.h"
#include "solver/pipeline.h"
#include "solver/refinement/sampling.h"
#include "solver/refinement/visibility.h"

namespace penumbra {
namespace {

constexpr std::size_t kChunk = 4096;       // segments drawn, traced and timed together (256 packets)
constexpr std::uint64_t kSeed = 0xBE4C4;   // the same segments on every run, path and thread count
constexpr int kDrawAttempts = 1000;        // draws of a patch pair, or of points on one, before giving up

struct Segments {
  std::vector<Vec3> from, from_normal, to, to_normal;
};

// Segments between uniform points of two patches drawn by area, each point in front of the other's
// patch, as the refiner's pairs face each other. --coherent: the 16 segments of a packet join one pair
// of elements, as one link's bundle does: cells of side 2^-depth of the two patches' unit squares (the
// element tree's depth, on quads exactly); --random: each segment its own pair of patches.
class SegmentDrawer {
 public:
  SegmentDrawer(const Scene& scene, int depth) : scene_(scene), cells_per_side_(1 << depth) {
    double total = 0;
    for (const Patch& p : scene.patches) cumulative_area_.push_back(total += p.area);
  }

  // Segments [first, first + count) of the run, first a multiple of kChunk.
  void draw(std::size_t first, std::size_t count, bool coherent, Segments& out) const {
    SampleRng rng(mix_seed(kSeed, first / kChunk));
    for (auto* v : {&out.from, &out.from_normal, &out.to, &out.to_normal}) v->resize(count);
    Cell a, b;
    for (std::size_t i = 0; i < count; ++i) {
      Vec3 x, y;
      if (!coherent) {
        draw_pair(rng, 1, a, b, x, y);
      } else if (i % 16 == 0) {
        draw_pair(rng, cells_per_side_, a, b, x, y);
      } else if (!draw_facing_points(rng, a, b, x, y)) {
        // The cells face each other only in a sliver: repeat the packet's first segment rather than loop on.
        x = out.from[i - i % 16];
        y = out.to[i - i % 16];
      }
      out.from[i] = x;
      out.to[i] = y;
      out.from_normal[i] = scene_.patches[a.patch].normal;
      out.to_normal[i] = scene_.patches[b.patch].normal;
    }
  }

 private:
  struct Cell {
    int patch = 0;
    double u0 = 0, v0 = 0, side = 1;  // [u0, u0 + side) x [v0, v0 + side) of the patch's unit square
  };

  Cell cell(SampleRng& rng, int cells_per_side) const {
    const double a = rng.uniform() * cumulative_area_.back();
    const auto it = std::upper_bound(cumulative_area_.begin(), cumulative_area_.end(), a);
    Cell c;
    c.patch = static_cast<int>(std::min<std::size_t>(it - cumulative_area_.begin(), cumulative_area_.size() - 1));
    c.side = 1.0 / cells_per_side;
    c.u0 = std::floor(rng.uniform() * cells_per_side) * c.side;
    c.v0 = std::floor(rng.uniform() * cells_per_side) * c.side;
    return c;
  }

  Vec3 point(const Cell& c, SampleRng& rng) const {
    const Patch& patch = scene_.patches[c.patch];
    const double u = c.u0 + c.side * rng.uniform(), v = c.v0 + c.side * rng.uniform();
    return polygon_point(patch.corners, patch.corner_count, u, v);
  }

  bool faces(const Cell& a, const Vec3& x, const Cell& b, const Vec3& y) const {
    return glm::dot(y - x, scene_.patches[a.patch].normal) > 0 && glm::dot(x - y, scene_.patches[b.patch].normal) > 0;
  }

  bool draw_facing_points(SampleRng& rng, const Cell& a, const Cell& b, Vec3& x, Vec3& y) const {
    for (int attempt = 0; attempt < kDrawAttempts; ++attempt) {
      x = point(a, rng);
      y = point(b, rng);
      if (faces(a, x, b, y)) return true;
    }
    return false;
  }

  // New cells for every point pair, so that the accepted segments are uniform over the facing pairs of
  // points by area (a pair of cells that never face costs one draw, not kDrawAttempts).
  void draw_pair(SampleRng& rng, int cells_per_side, Cell& a, Cell& b, Vec3& x, Vec3& y) const {
    for (int attempt = 0; attempt < kDrawAttempts; ++attempt) {
      a = cell(rng, cells_per_side);
      b = cell(rng, cells_per_side);
      x = point(a, rng);
      y = point(b, rng);
      if (a.patch != b.patch && faces(a, x, b, y)) return;
    }
    throw InputError(scene_.path, 0, fmt::format("bench-rays: no two patches faced each other in {} draws", kDrawAttempts));
  }

  const Scene& scene_;
  int cells_per_side_;
  std::vector<double> cumulative_area_;
};

struct PathResult {
  const char* name;
  std::uint64_t rays = 0;
  double thread_seconds = 0;      // steady clock, summed over threads
  double thread_cpu_seconds = 0;  // the threads' CPU clocks: what a loaded machine does not inflate
  std::uint64_t blocked = 0;
  std::uint64_t disagreements = 0;  // segments answered otherwise than by visible() (the plain loops only)
  double rays_per_thread_second() const { return thread_seconds > 0 ? static_cast<double>(rays) / thread_seconds : 0.0; }
  double rays_per_cpu_second() const { return thread_cpu_seconds > 0 ? static_cast<double>(rays) / thread_cpu_seconds : 0.0; }
};

// Runs trace(first, count, segments) over every chunk on the threads allowed; sums the seconds it reports.
template <class Trace>
TracedSeconds over_chunks(const SegmentDrawer& drawer, std::size_t segments, bool coherent, Trace trace) {
  tbb::combinable<TracedSeconds> seconds;
  const std::size_t chunks = (segments + kChunk - 1) / kChunk;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chunks, 1), [&](const auto& range) {
    enable_flush_to_zero();
    Segments s;
    for (std::size_t c = range.begin(); c != range.end(); ++c) {
      const std::size_t first = c * kChunk, count = std::min(kChunk, segments - first);
      drawer.draw(first, count, coherent, s);
      const TracedSeconds traced = trace(first, count, s);
      seconds.local().wall += traced.wall;
      seconds.local().cpu += traced.cpu;
    }
  });
  return seconds.combine([](TracedSeconds a, const TracedSeconds& b) { return TracedSeconds{a.wall + b.wall, a.cpu + b.cpu}; });
}

}  // namespace

void setup_bench_rays(CLI::App& app, BenchRaysOptions& o) {
  CLI::App* bench = app.add_subcommand(
      "bench-rays", "Time occlusion rays on a scene's Embree BVH: the bake's VisibilityOracle beside plain rtcOccluded16/1");
  bench->add_option("scene", o.scene, "OBJ scene")->required()->check(CLI::ExistingFile);
  bench->add_option("--rays", o.rays, "segments each of the three paths traces (at least 1)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  o.solver.add_to(*bench, {"threads"});
  bench->add_flag("--coherent", o.coherent,
                  "the 16 segments of each packet join one pair of patches (of elements with --depth), as one link's "
                  "bundle does (the default)");
  bench->add_flag("--random", o.random, "every segment joins a patch pair of its own: incoherent packets");
  bench->add_option("--depth", o.depth,
                    "coherent packets join two elements this deep in their patches' element trees (cells of side "
                    "2^-depth), as a link at that depth does; 0 = whole patches")
      ->capture_default_str();
  bench->add_flag("--json", o.json, "print one JSON line on stdout instead of the table");
}

int run_bench_rays(const BenchRaysOptions& o) {
  const SolverSettings settings = o.solver.settings();
  validate_settings(settings);
  if (o.coherent && o.random) throw OptionError("bench-rays: give --coherent or --random, not both");
  if (o.depth < 0 || o.depth > 16) throw OptionError(fmt::format("--depth {} must be in 0..16", o.depth));
  std::optional<tbb::global_control> thread_limit;
  if (settings.threads > 0) thread_limit.emplace(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(settings.threads));
  const std::size_t threads = tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism);
  const Scene scene = load_obj(o.scene);
  std::size_t triangles = 0;
  for (const Patch& p : scene.patches) triangles += p.corner_count - 2;
  const VisibilityOracle oracle(scene);
  const SegmentDrawer drawer(scene, o.depth);
  const bool coherent = !o.random;
  const std::size_t n = o.rays;

  // visible() first: its answers are what the plain loops are held to.
  std::vector<char> reference(n);
  // The oracle times itself on the steady clock, as in a bake; the CPU clock is read around each chunk.
  const TracedSeconds visible_seconds = over_chunks(drawer, n, coherent, [&](std::size_t first, std::size_t count, const Segments& s) {
    const double cpu_start = thread_cpu_seconds();
    bool answers[16];
    for (std::size_t k = 0; k < count; k += 16) {
      const int lanes = static_cast<int>(std::min<std::size_t>(16, count - k));
      if (coherent)
        oracle.visible(&s.from[k], s.from_normal[k], &s.to[k], s.to_normal[k], lanes, answers);
      else
        oracle.visible(&s.from[k], &s.from_normal[k], &s.to[k], &s.to_normal[k], lanes, answers);
      std::copy(answers, answers + lanes, reference.begin() + static_cast<std::ptrdiff_t>(first + k));
    }
    return TracedSeconds{0, thread_cpu_seconds() - cpu_start};
  });
  const VisibilityWork work = oracle.work();
  PathResult visible{"visible"};
  visible.rays = work.rays;
  visible.thread_seconds = work.thread_seconds;
  visible.thread_cpu_seconds = visible_seconds.cpu;
  visible.blocked = static_cast<std::uint64_t>(std::count(reference.begin(), reference.end(), 0));

  std::vector<PathResult> results{visible};
  for (const auto& [call, name] : {std::pair{OcclusionCall::packet16, "occluded16"}, std::pair{OcclusionCall::single, "occluded1"}}) {
    PathResult r{name};
    std::atomic<std::uint64_t> rays{0}, blocked{0}, disagreements{0};
    const TracedSeconds traced = over_chunks(drawer, n, coherent, [&](std::size_t first, std::size_t count, const Segments& s) {
      const std::unique_ptr<bool[]> answers(new bool[count]);
      const TracedSeconds seconds = oracle.trace_plain(call, s.from.data(), s.from_normal.data(), s.to.data(),
                                                s.to_normal.data(), count, answers.get());
      std::uint64_t chunk_blocked = 0, chunk_disagreements = 0;
      for (std::size_t i = 0; i < count; ++i) {
        chunk_blocked += !answers[i];
        chunk_disagreements += answers[i] != reference[first + i];
      }
      rays += count;
      blocked += chunk_blocked;
      disagreements += chunk_disagreements;
      return seconds;
    });
    r.thread_seconds = traced.wall;
    r.thread_cpu_seconds = traced.cpu;
    r.rays = rays;
    r.blocked = blocked;
    r.disagreements = disagreements;
    results.push_back(r);
  }

  const char* mode = coherent ? "coherent" : "random";
  if (o.json) {
    nlohmann::json paths = nlohmann::json::object();
    for (const PathResult& r : results) {
      paths[r.name] = {{"rays", r.rays},
                       {"thread_seconds", r.thread_seconds},
                       {"rays_per_thread_second", r.rays_per_thread_second()},
                       {"thread_cpu_seconds", r.thread_cpu_seconds},
                       {"rays_per_cpu_second", r.rays_per_cpu_second()},
                       {"blocked", r.blocked}};
      if (&r != &results.front()) paths[r.name]["disagreements"] = r.disagreements;
    }
    const nlohmann::json line = {{"scene", o.scene}, {"triangles", triangles}, {"segments", n}, {"mode", mode},
                                 {"depth", o.depth}, {"threads", threads}, {"paths", paths}};
    std::printf("%s\n", line.dump().c_str());
    return 0;
  }
  const std::string packets = coherent ? fmt::format("coherent: 16 per pair of depth-{} elements", o.depth)
                                       : std::string("random: a patch pair each");
  std::printf("%s: %zu triangles, %zu segments (%s), %zu threads\n", o.scene.c_str(), triangles, n, packets.c_str(),
              threads);
  std::printf("%-12s %18s %16s %12s %14s\n", "path", "Mrays/thread-s", "Mrays/CPU-s", "blocked", "disagreements");
  for (const PathResult& r : results)
    std::printf("%-12s %18.2f %16.2f %12llu %14s\n", r.name, r.rays_per_thread_second() / 1e6, r.rays_per_cpu_second() / 1e6,
                static_cast<unsigned long long>(r.blocked),
                &r == &results.front() ? "(reference)" : std::to_string(r.disagreements).c_str());
  return 0;
}

}  // namespace penumbra

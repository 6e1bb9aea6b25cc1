// Visibility between surface points, traced with Embree 3. One owner of the device and the scene;
// occlusion rays in bundles of up to 16 (one rtcOccluded16 packet per link's samples).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "solver/scene/scene.h"

typedef struct RTCDeviceTy* RTCDevice;
typedef struct RTCSceneTy* RTCScene;

namespace penumbra {

// Rays traced and the seconds spent tracing them, summed over the threads that traced.
struct VisibilityWork {
  std::uint64_t rays = 0;
  double thread_seconds = 0;
  double rays_per_thread_second() const { return thread_seconds > 0 ? static_cast<double>(rays) / thread_seconds : 0.0; }
};

// The plain Embree calls that `penumbra bench-rays` times beside visible().
enum class OcclusionCall { packet16, single };

// Seconds spent in some calls: on the steady clock, and on the calling thread's CPU clock, which other
// work sharing the machine does not inflate.
struct TracedSeconds {
  double wall = 0, cpu = 0;
};

class VisibilityOracle {
 public:
  explicit VisibilityOracle(const Scene& scene);
  ~VisibilityOracle();
  VisibilityOracle(const VisibilityOracle&) = delete;
  VisibilityOracle& operator=(const VisibilityOracle&) = delete;

  // visible[i] = whether the segment from[i] -> to[i] is unblocked, for i < count <= 16. End points
  // are lifted off their surfaces along the given normals by a distance relative to the scene's size.
  void visible(const Vec3* from, const Vec3& from_normal, const Vec3* to, const Vec3& to_normal,
               int count, bool* visible) const;
  // The same for segments that all start at one point, to one surface or to a surface each.
  void visible(const Vec3& from, const Vec3& from_normal, const Vec3* to, const Vec3& to_normal, int count,
               bool* visible) const;
  void visible(const Vec3& from, const Vec3& from_normal, const Vec3* to, const Vec3* to_normals, int count,
               bool* visible) const;
  // The same with a normal per segment, for segments between unrelated surfaces (bench-rays --random).
  void visible(const Vec3* from, const Vec3* from_normals, const Vec3* to, const Vec3* to_normals,
               int count, bool* visible) const;
  // Whether the ray from `from` (lifted off its surface along from_normal) in `direction` first meets
  // the front of a surface, or nothing: false where it meets a back face, the inside of a solid.
  bool reaches_front_or_escapes(const Vec3& from, const Vec3& from_normal, const Vec3& direction) const;
  // What visible() has traced so far, over every thread; the seconds from every 16th call, scaled up.
  VisibilityWork work() const;
  // How far end points are lifted off their surfaces, in scene units: what a shaft must hold.
  double lift() const;

  // bench-rays' plain Embree loop: the packets visible() builds for these segments, per-segment normals,
  // traced as they are by rtcOccluded16 or lane by lane by rtcOccluded1. Writes the answers as visible()
  // does and returns the seconds inside those Embree calls alone (not counted in work()).
  TracedSeconds trace_plain(OcclusionCall call, const Vec3* from, const Vec3* from_normals, const Vec3* to,
                     const Vec3* to_normals, std::size_t count, bool* visible) const;

 private:
  // from_stride 0: every segment from from[0]; normal_stride 0: one normal for every segment; 1: one each.
  void trace(const Vec3* from, int from_stride, const Vec3* from_normals, const Vec3* to, const Vec3* to_normals,
             int normal_stride, int count, bool* visible) const;

  struct ThreadWork;  // per-thread counters: timing adds no contention between tracing threads
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  // Embree traces in float. Rays and triangles are handed over in the scene's own frame (centred on
  // its bounds, unit size), so that a scene scaled by any factor rounds to the same floats.
  Vec3 centre_;
  double size_;
  std::vector<Vec3> triangle_normals_;  // front normal of each triangle handed to Embree (its patch's)
  std::unique_ptr<ThreadWork> work_;
};

// Flush denormals to zero in the calling thread, as Embree recommends for tracing threads.
void enable_flush_to_zero();

// The calling thread's CPU time so far (CLOCK_THREAD_CPUTIME_ID; a system call: time batches, not packets).
double thread_cpu_seconds();

}  // namespace penumbra

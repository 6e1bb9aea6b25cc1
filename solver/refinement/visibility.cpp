#include "solver/refinement/visibility.h"

#include <embree3/rtcore.h>
#include <pmmintrin.h>
#include <tbb/cache_aligned_allocator.h>
#include <tbb/enumerable_thread_specific.h>
#include <time.h>
#include <xmmintrin.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "solver/errors.h"

namespace penumbra {
namespace {

using Clock = std::chrono::steady_clock;

constexpr double kOffset = 1e-5;  // end points are lifted this far off their surfaces, in the scene's frame

// Embree reports errors through this callback from inside its calls; check_device throws afterwards,
// since an exception must not unwind through Embree's C frames.
thread_local std::string last_embree_message;

void record_embree_error(void*, RTCError, const char* message) {
  last_embree_message = message ? message : "unknown error";
}

void check_device(RTCDevice device, const char* what) {
  if (rtcGetDeviceError(device) != RTC_ERROR_NONE)
    throw Error(fmt::format("Embree failed to {}: {}", what, last_embree_message));
}

Vec3 in_scene_frame(const Vec3& p, const Vec3& centre, double size) { return (p - centre) / size; }

struct Packet {
  RTCRay16 rays;
  alignas(64) int valid[16];
};

// Up to 16 segments as one packet; normal i of a side is normals[i * normal_stride], and segment i
// starts at from[i * from_stride] (0: every segment from one point, lifted once).
void fill_packet(const Vec3& centre, double size, const Vec3* from, int from_stride, const Vec3* from_normals, const Vec3* to,
                 const Vec3* to_normals, int normal_stride, int count, Packet& packet) {
  const Vec3 common_origin = from_stride == 0 ? in_scene_frame(from[0], centre, size) + kOffset * from_normals[0] : Vec3(0.0);
  RTCRay16& rays = packet.rays;
  for (int i = 0; i < 16; ++i) {
    packet.valid[i] = i < count ? -1 : 0;
    if (i >= count) {
      rays.org_x[i] = rays.org_y[i] = rays.org_z[i] = 0;
      rays.dir_x[i] = rays.dir_y[i] = 0;
      rays.dir_z[i] = 1;
      rays.tnear[i] = 0;
      rays.tfar[i] = 0;
      rays.time[i] = 0;
      rays.mask[i] = rays.id[i] = rays.flags[i] = 0;
      continue;
    }
    const Vec3 origin = from_stride == 0 ? common_origin
                                         : in_scene_frame(from[i], centre, size) + kOffset * from_normals[i * normal_stride];
    const Vec3 target = in_scene_frame(to[i], centre, size) + kOffset * to_normals[i * normal_stride];
    const Vec3 direction = target - origin;
    const double length = glm::length(direction);
    rays.org_x[i] = static_cast<float>(origin.x);
    rays.org_y[i] = static_cast<float>(origin.y);
    rays.org_z[i] = static_cast<float>(origin.z);
    rays.dir_x[i] = static_cast<float>(direction.x);
    rays.dir_y[i] = static_cast<float>(direction.y);
    rays.dir_z[i] = static_cast<float>(direction.z);
    // The direction spans the segment, so t runs 0..1; stop short of both ends by the offset.
    const double margin = length > 0 ? kOffset / length : 0.5;
    rays.tnear[i] = static_cast<float>(std::min(margin, 0.5));
    rays.tfar[i] = static_cast<float>(std::max(1 - margin, 0.5));
    rays.time[i] = 0;
    rays.mask[i] = 0xFFFFFFFFu;
    rays.id[i] = static_cast<unsigned>(i);
    rays.flags[i] = 0;
  }
}

RTCIntersectContext occlusion_context() {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  return context;
}

}  // namespace

// One traced call in this many is timed and the time scaled up: two clock reads per packet were 4% of
// a bake, and the calls a thread makes are many and alike enough for the sample to stand for them.
constexpr std::uint64_t kTimedCallStride = 16;

struct VisibilityOracle::ThreadWork {
  struct Counts {
    std::uint64_t rays = 0;
    std::uint64_t calls = 0, timed_calls = 0;
    Clock::duration traced{0};  // by the timed calls alone
    bool time_next() {
      const bool timed = calls++ % kTimedCallStride == 0;
      timed_calls += timed;
      return timed;
    }
    void add(Clock::time_point start) { traced += Clock::now() - start; }
  };
  // A key per oracle: local() is one thread-specific lookup, with no lock and no shared cache line.
  tbb::enumerable_thread_specific<Counts, tbb::cache_aligned_allocator<Counts>, tbb::ets_key_per_instance> per_thread;
};

void enable_flush_to_zero() {
  _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
  _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
}

double thread_cpu_seconds() {
  timespec now{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
  return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
}

VisibilityOracle::VisibilityOracle(const Scene& scene)
    : centre_(0.5 * (scene.bounds_min + scene.bounds_max)),
      size_(scene.size() > 0 ? scene.size() : 1.0),
      work_(std::make_unique<ThreadWork>()) {
  // No "threads=N": with TBB, Embree holds that as a process-wide limit on parallelism for the
  // device's lifetime, which left refinement and the gather on one core. Occlusion answers do not
  // depend on how the BVH was built, so the results stay the same bits.
  device_ = rtcNewDevice(nullptr);
  if (!device_) throw Error("Embree: cannot create a device");
  rtcSetDeviceErrorFunction(device_, record_embree_error, nullptr);
  scene_ = rtcNewScene(device_);
  rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
  std::size_t triangle_count = 0;
  for (const Patch& p : scene.patches) triangle_count += p.corner_count - 2;
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 3 * triangle_count));
  auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), triangle_count));
  check_device(device_, "allocate geometry");
  std::size_t t = 0;
  for (const Patch& p : scene.patches) {
    for (int i = 1; i + 1 < p.corner_count; ++i, ++t) {
      triangle_normals_.push_back(p.normal);
      const Vec3 corners[3] = {p.corners[0], p.corners[i], p.corners[i + 1]};
      for (int j = 0; j < 3; ++j) {
        const Vec3 local = in_scene_frame(corners[j], centre_, size_);
        for (int a = 0; a < 3; ++a) vertices[9 * t + 3 * j + a] = static_cast<float>(local[a]);
        indices[3 * t + j] = static_cast<unsigned>(3 * t + j);
      }
    }
  }
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(scene_, geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(scene_);
  check_device(device_, "build the scene");
}

VisibilityOracle::~VisibilityOracle() {
  if (scene_) rtcReleaseScene(scene_);
  if (device_) rtcReleaseDevice(device_);
}

void VisibilityOracle::visible(const Vec3* from, const Vec3& from_normal, const Vec3* to, const Vec3& to_normal,
                               int count, bool* visible) const {
  trace(from, 1, &from_normal, to, &to_normal, 0, count, visible);
}

void VisibilityOracle::visible(const Vec3& from, const Vec3& from_normal, const Vec3* to, const Vec3& to_normal,
                               int count, bool* visible) const {
  trace(&from, 0, &from_normal, to, &to_normal, 0, count, visible);
}

void VisibilityOracle::visible(const Vec3& from, const Vec3& from_normal, const Vec3* to, const Vec3* to_normals,
                               int count, bool* visible) const {
  trace(&from, 0, &from_normal, to, to_normals, 1, count, visible);
}

void VisibilityOracle::visible(const Vec3* from, const Vec3* from_normals, const Vec3* to, const Vec3* to_normals,
                               int count, bool* visible) const {
  trace(from, 1, from_normals, to, to_normals, 1, count, visible);
}

void VisibilityOracle::trace(const Vec3* from, int from_stride, const Vec3* from_normals, const Vec3* to,
                             const Vec3* to_normals, int normal_stride, int count, bool* visible) const {
  ThreadWork::Counts& counts = work_->per_thread.local();
  const bool timed = counts.time_next();
  const Clock::time_point start = timed ? Clock::now() : Clock::time_point{};
  alignas(64) Packet packet;
  fill_packet(centre_, size_, from, from_stride, from_normals, to, to_normals, normal_stride, count, packet);
  RTCIntersectContext context = occlusion_context();
  rtcOccluded16(packet.valid, scene_, &context, &packet.rays);
  for (int i = 0; i < count; ++i) visible[i] = packet.rays.tfar[i] >= 0;
  if (timed) counts.add(start);
  counts.rays += static_cast<std::uint64_t>(count);
}

bool VisibilityOracle::reaches_front_or_escapes(const Vec3& from, const Vec3& from_normal, const Vec3& direction) const {
  ThreadWork::Counts& counts = work_->per_thread.local();
  const bool timed = counts.time_next();
  const Clock::time_point start = timed ? Clock::now() : Clock::time_point{};
  const Vec3 origin = in_scene_frame(from, centre_, size_) + kOffset * from_normal;
  RTCRayHit hit{};
  hit.ray.org_x = static_cast<float>(origin.x);
  hit.ray.org_y = static_cast<float>(origin.y);
  hit.ray.org_z = static_cast<float>(origin.z);
  hit.ray.dir_x = static_cast<float>(direction.x);
  hit.ray.dir_y = static_cast<float>(direction.y);
  hit.ray.dir_z = static_cast<float>(direction.z);
  hit.ray.tnear = 0;
  hit.ray.tfar = std::numeric_limits<float>::infinity();
  hit.ray.mask = 0xFFFFFFFFu;
  hit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  rtcIntersect1(scene_, &context, &hit);
  if (timed) counts.add(start);
  ++counts.rays;
  return hit.hit.geomID == RTC_INVALID_GEOMETRY_ID || glm::dot(triangle_normals_[hit.hit.primID], direction) < 0;
}

double VisibilityOracle::lift() const { return kOffset * size_; }

VisibilityWork VisibilityOracle::work() const {
  VisibilityWork total;
  for (const ThreadWork::Counts& counts : work_->per_thread) {
    total.rays += counts.rays;
    if (counts.timed_calls > 0)
      total.thread_seconds += std::chrono::duration<double>(counts.traced).count() * static_cast<double>(counts.calls) /
                              static_cast<double>(counts.timed_calls);
  }
  return total;
}

TracedSeconds VisibilityOracle::trace_plain(OcclusionCall call, const Vec3* from, const Vec3* from_normals, const Vec3* to,
                                     const Vec3* to_normals, std::size_t count, bool* visible) const {
  std::vector<Packet> packets((count + 15) / 16);
  for (std::size_t p = 0; p < packets.size(); ++p) {
    const std::size_t first = 16 * p;
    fill_packet(centre_, size_, from + first, 1, from_normals + first, to + first, to_normals + first, 1,
                static_cast<int>(std::min<std::size_t>(16, count - first)), packets[p]);
  }
  RTCIntersectContext context = occlusion_context();
  if (call == OcclusionCall::packet16) {
    const double cpu_start = thread_cpu_seconds();
    const Clock::time_point start = Clock::now();
    for (Packet& packet : packets) rtcOccluded16(packet.valid, scene_, &context, &packet.rays);
    const TracedSeconds traced{std::chrono::duration<double>(Clock::now() - start).count(), thread_cpu_seconds() - cpu_start};
    for (std::size_t i = 0; i < count; ++i) visible[i] = packets[i / 16].rays.tfar[i % 16] >= 0;
    return traced;
  }
  std::vector<RTCRay> rays(count);
  for (std::size_t i = 0; i < count; ++i) {
    const RTCRay16& lanes = packets[i / 16].rays;
    const std::size_t k = i % 16;
    rays[i] = {lanes.org_x[k], lanes.org_y[k], lanes.org_z[k], lanes.tnear[k], lanes.dir_x[k], lanes.dir_y[k],
               lanes.dir_z[k], lanes.time[k], lanes.tfar[k], lanes.mask[k], lanes.id[k], lanes.flags[k]};
  }
  const double cpu_start = thread_cpu_seconds();
  const Clock::time_point start = Clock::now();
  for (RTCRay& ray : rays) rtcOccluded1(scene_, &context, &ray);
  const TracedSeconds traced{std::chrono::duration<double>(Clock::now() - start).count(), thread_cpu_seconds() - cpu_start};
  for (std::size_t i = 0; i < count; ++i) visible[i] = rays[i].tfar >= 0;
  return traced;
}

}  // namespace penumbra

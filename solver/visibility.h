// Visibility between surface points, traced with Embree 3. One owner of the device and the scene;
// occlusion rays in bundles of up to 16 (one rtcOccluded16 packet per link's samples).
#pragma once

#include <atomic>
#include <cstdint>

#include "solver/scene.h"

typedef struct RTCDeviceTy* RTCDevice;
typedef struct RTCSceneTy* RTCScene;

namespace penumbra {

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
  std::uint64_t rays_cast() const { return rays_.load(std::memory_order_relaxed); }

 private:
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  double offset_;
  mutable std::atomic<std::uint64_t> rays_{0};
};

// Flush denormals to zero in the calling thread, as Embree recommends for tracing threads.
void enable_flush_to_zero();

}  // namespace penumbra

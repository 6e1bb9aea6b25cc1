// Visibility between surface points, traced with Embree 3. One owner of the device and the scene;
// occlusion rays in bundles of up to 16 (one rtcOccluded16 packet per link's samples).
#pragma once

#include <atomic>
#include <cstdint>

#include "solver/scene/scene.h"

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
  // The same, each end point lifted along its own surface's normal (points on many patches: clusters).
  void visible(const Vec3* from, const Vec3* from_normals, const Vec3* to, const Vec3* to_normals,
               int count, bool* visible) const;
  std::uint64_t rays_cast() const { return rays_.load(std::memory_order_relaxed); }

 private:
  // Embree traces in float. Rays and triangles are handed over in the scene's own frame (centred on
  // its bounds, unit size), so that a scene scaled by any factor rounds to the same floats.
  static constexpr double kOffset = 1e-5;  // end points are lifted this far off their surfaces
  Vec3 to_local(const Vec3& p) const { return (p - centre_) / size_; }

  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  Vec3 centre_;
  double size_;
  mutable std::atomic<std::uint64_t> rays_{0};
};

// Flush denormals to zero in the calling thread, as Embree recommends for tracing threads.
void enable_flush_to_zero();

}  // namespace penumbra

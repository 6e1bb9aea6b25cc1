#include "solver/solve/cluster_transfer.h"

#include <cmath>

#include <tbb/parallel_for.h>

namespace penumbra {
namespace {

// The signed axis a normal lies nearest: 0..5 for +x, -x, +y, -y, +z, -z.
int nearest_axis(const Vec3& n) {
  const Vec3 a = glm::abs(n);
  const int axis = a.x >= a.y && a.x >= a.z ? 0 : a.y >= a.z ? 1 : 2;
  return 2 * axis + (n[axis] < 0 ? 1 : 0);
}

}  // namespace

ClusterTransfer::ClusterTransfer(const Scene& scene, const ClusterTree& tree, const std::vector<ClusterLink>& links)
    : scene_(scene), tree_(tree), links_(links.size()) {
  const std::size_t nodes = tree.nodes().size();
  std::vector<std::size_t> count(nodes + 1, 0);
  for (const ClusterLink& l : links) ++count[l.a], ++count[l.b];
  incoming_begin_.assign(nodes + 1, 0);
  for (std::size_t n = 0; n < nodes; ++n) incoming_begin_[n + 1] = incoming_begin_[n] + count[n];
  incoming_.resize(incoming_begin_.back());
  std::vector<std::size_t> fill(incoming_begin_.begin(), incoming_begin_.end() - 1);
  for (const ClusterLink& l : links) {
    incoming_[fill[l.a]++] = {l.b, l.visible_fraction};
    incoming_[fill[l.b]++] = {l.a, l.visible_fraction};
  }
}

std::vector<Rgb> ClusterTransfer::irradiance(const std::vector<Rgb>& patch_radiosity, int channels) const {
  const std::vector<ClusterNode>& nodes = tree_.nodes();
  std::vector<Intensity> intensity(nodes.size());
  // Children come after their parent in the tree's order: summed from the last node back.
  for (std::size_t i = nodes.size(); i-- > 0;) {
    Intensity& sum = intensity[i];
    sum.fill(Vec3(0.0));
    const ClusterNode& node = nodes[i];
    if (node.is_leaf()) {
      const int p = tree_.patches()[node.first];
      const Patch& patch = scene_.patches[p];
      const int axis = nearest_axis(patch.normal);
      for (int c = 0; c < channels; ++c) sum[3 * axis + c] = patch_radiosity[p][c] * patch.area * patch.normal;
      continue;
    }
    for (int child : node.children)
      for (int k = 0; k < 18; ++k) sum[k] += intensity[child][k];
  }
  std::vector<Rgb> out(scene_.patches.size(), Rgb(0.0));
  if (links_ == 0) return out;
  // What each link's source sends toward the centroid of its receiving end, once per link; each patch
  // under that end then takes it with its own distance and cosine.
  std::vector<Rgb> sent(incoming_.size(), Rgb(0.0));
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nodes.size(), 256), [&](const auto& range) {
    for (std::size_t n = range.begin(); n != range.end(); ++n)
      for (std::size_t i = incoming_begin_[n]; i < incoming_begin_[n + 1]; ++i) {
        const Vec3 offset = nodes[n].centroid - nodes[incoming_[i].source].centroid;
        const double length = glm::length(offset);
        if (!(length > 0)) continue;
        const Intensity& source = intensity[incoming_[i].source];
        for (int c = 0; c < channels; ++c) {
          double toward = 0;
          for (int axis = 0; axis < 6; ++axis) toward += std::max(0.0, glm::dot(source[3 * axis + c], offset));
          sent[i][c] = incoming_[i].visible_fraction * toward / (M_PI * length);
        }
      }
  });
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, scene_.patches.size(), 256), [&](const auto& range) {
    for (std::size_t p = range.begin(); p != range.end(); ++p) {
      const Patch& patch = scene_.patches[p];
      const Vec3 centroid = patch.centroid();
      Rgb received(0.0);
      for (int n = tree_.leaf_of(static_cast<int>(p)); n >= 0; n = nodes[n].parent)
        for (std::size_t i = incoming_begin_[n]; i < incoming_begin_[n + 1]; ++i) {
          const Vec3 offset = centroid - nodes[incoming_[i].source].centroid;
          const double distance2 = glm::dot(offset, offset);
          const double cos_receiver = -glm::dot(patch.normal, offset);
          if (cos_receiver <= 0 || !(distance2 > 0)) continue;
          received += sent[i] * (cos_receiver / (distance2 * std::sqrt(distance2)));
        }
      if (channels == 1) received.g = received.b = received.r;
      out[p] = received;
    }
  });
  return out;
}

std::vector<double> ClusterTransfer::form_factor_sums() const {
  const std::vector<Rgb> unit = irradiance(std::vector<Rgb>(scene_.patches.size(), Rgb(1.0)), 1);
  std::vector<double> sums(unit.size());
  for (std::size_t p = 0; p < unit.size(); ++p) sums[p] = unit[p].r;
  return sums;
}

}  // namespace penumbra

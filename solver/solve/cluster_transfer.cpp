#include "solver/solve/cluster_transfer.h"

#include <cmath>

#include <tbb/parallel_for.h>

#include "solver/math/geometry.h"

namespace penumbra {
namespace {

// The signed axis a normal lies nearest: 0..5 for +x, -x, +y, -y, +z, -z.
int nearest_axis(const Vec3& n) {
  const Vec3 a = glm::abs(n);
  const int axis = a.x >= a.y && a.x >= a.z ? 0 : a.y >= a.z ? 1 : 2;
  return 2 * axis + (n[axis] < 0 ? 1 : 0);
}

// The part of a sum of B A n (or of A n) that faces along offset, times offset's length.
double toward(const Vec3& summed, const Vec3& offset) { return std::max(0.0, glm::dot(summed, offset)); }

}  // namespace

ClusterTransfer::ClusterTransfer(const Hierarchy& hierarchy, const ClusterTree& tree,
                                 const std::vector<ClusterLink>& links, std::size_t element_count)
    : hierarchy_(hierarchy), scene_(hierarchy.scene()), tree_(tree), links_(links.size()), element_count_(element_count) {
  const std::size_t nodes = tree.nodes().size();
  std::vector<std::size_t> node_count(nodes + 1, 0), element_count_of(element_count + 1, 0);
  const auto count = [&](const LinkEnd& end) {
    if (end.element) {
      if (element_count_of[end.element->index]++ == 0) receiving_elements_.push_back(end.element);
    } else {
      ++node_count[end.node];
    }
  };
  for (const ClusterLink& l : links) count(l.a), count(l.b);
  node_begin_.assign(nodes + 1, 0);
  for (std::size_t n = 0; n < nodes; ++n) node_begin_[n + 1] = node_begin_[n] + node_count[n];
  element_begin_.assign(element_count + 1, 0);
  for (std::size_t e = 0; e < element_count; ++e) element_begin_[e + 1] = element_begin_[e] + element_count_of[e];
  node_incoming_.resize(node_begin_.back());
  element_incoming_.resize(element_begin_.back());
  std::vector<std::size_t> node_fill(node_begin_.begin(), node_begin_.end() - 1);
  std::vector<std::size_t> element_fill(element_begin_.begin(), element_begin_.end() - 1);
  const auto add = [&](const LinkEnd& to, const LinkEnd& from, float visible_fraction) {
    const Incoming in{from, centroid_of(from), visible_fraction};
    if (to.element)
      element_incoming_[element_fill[to.element->index]++] = in;
    else
      node_incoming_[node_fill[to.node]++] = in;
  };
  for (const ClusterLink& l : links) {
    add(l.a, l.b, l.visible_fraction);
    add(l.b, l.a, l.visible_fraction);
  }
}

Vec3 ClusterTransfer::centroid_of(const LinkEnd& end) const {
  return end.element ? corner_mean(end.element->corners, end.element->corner_count) : tree_.node(end.node).centroid;
}

std::vector<Rgb> ClusterTransfer::irradiance(const std::vector<Rgb>& element_radiosity, int channels) const {
  std::vector<Rgb> out(element_count_, Rgb(0.0));
  if (links_ == 0) return out;
  const std::vector<ClusterNode>& nodes = tree_.nodes();
  std::vector<Intensity> intensity(nodes.size());
  // Children come after their parent in the tree's order: summed from the last node back.
  for (std::size_t i = nodes.size(); i-- > 0;) {
    Intensity& sum = intensity[i];
    sum.fill(Vec3(0.0));
    const ClusterNode& node = nodes[i];
    if (node.is_leaf()) {
      const Element& root = hierarchy_.root(tree_.patches()[node.first]);
      const Patch& patch = scene_.patches[root.patch];
      const int axis = nearest_axis(patch.normal);
      for (int c = 0; c < channels; ++c) sum[3 * axis + c] = element_radiosity[root.index][c] * root.area * patch.normal;
      continue;
    }
    for (int child : node.children)
      for (int k = 0; k < 18; ++k) sum[k] += intensity[child][k];
  }
  // What the source sends toward `offset` (from it to the receiving end), per unit of offset's length.
  const auto sent = [&](const Incoming& in, const Vec3& offset) {
    Rgb light(0.0);
    const double length = glm::length(offset);
    if (!(length > 0)) return light;
    const double scale = in.visible_fraction / (M_PI * length);
    if (in.source.element) {
      const Element& e = *in.source.element;
      const double t = toward(e.area * scene_.patches[e.patch].normal, offset) * scale;
      for (int c = 0; c < channels; ++c) light[c] = element_radiosity[e.index][c] * t;
      return light;
    }
    const Intensity& source = intensity[in.source.node];
    for (int c = 0; c < channels; ++c) {
      double sum = 0;
      for (int axis = 0; axis < 6; ++axis) sum += toward(source[3 * axis + c], offset);
      light[c] = sum * scale;
    }
    return light;
  };
  // Irradiance at a point with normal n from what a source sends toward the receiving end.
  const auto received = [&](const Incoming& in, const Rgb& light, const Vec3& point, const Vec3& normal) {
    const Vec3 offset = point - in.source_centroid;
    const double distance2 = glm::dot(offset, offset);
    const double cos_receiver = -glm::dot(normal, offset);
    if (cos_receiver <= 0 || !(distance2 > 0)) return Rgb(0.0);
    return light * (cos_receiver / (distance2 * std::sqrt(distance2)));
  };
  std::vector<Rgb> node_sent(node_incoming_.size(), Rgb(0.0));
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nodes.size(), 256), [&](const auto& range) {
    for (std::size_t n = range.begin(); n != range.end(); ++n)
      for (std::size_t i = node_begin_[n]; i < node_begin_[n + 1]; ++i)
        node_sent[i] = sent(node_incoming_[i], nodes[n].centroid - node_incoming_[i].source_centroid);
  });
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, scene_.patches.size(), 256), [&](const auto& range) {
    for (std::size_t p = range.begin(); p != range.end(); ++p) {
      const Patch& patch = scene_.patches[p];
      const Vec3 centroid = patch.centroid();
      Rgb sum(0.0);
      for (int n = tree_.leaf_of(static_cast<int>(p)); n >= 0; n = nodes[n].parent)
        for (std::size_t i = node_begin_[n]; i < node_begin_[n + 1]; ++i)
          sum += received(node_incoming_[i], node_sent[i], centroid, patch.normal);
      out[hierarchy_.root(static_cast<int>(p)).index] = sum;
    }
  });
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, receiving_elements_.size(), 64), [&](const auto& range) {
    for (std::size_t k = range.begin(); k != range.end(); ++k) {
      const Element& e = *receiving_elements_[k];
      const Vec3 centroid = corner_mean(e.corners, e.corner_count);
      const Vec3& normal = scene_.patches[e.patch].normal;
      Rgb sum(0.0);
      for (std::size_t i = element_begin_[e.index]; i < element_begin_[e.index + 1]; ++i) {
        const Incoming& in = element_incoming_[i];
        sum += received(in, sent(in, centroid - in.source_centroid), centroid, normal);
      }
      out[e.index] += sum;
    }
  });
  if (channels == 1)
    for (Rgb& e : out) e.g = e.b = e.r;
  return out;
}

std::vector<double> ClusterTransfer::form_factor_sums() const {
  const std::vector<Rgb> unit = irradiance(std::vector<Rgb>(element_count_, Rgb(1.0)), 1);
  std::vector<double> sums(unit.size());
  for (std::size_t e = 0; e < unit.size(); ++e) sums[e] = unit[e].r;
  return sums;
}

}  // namespace penumbra

// Light along cluster links (solver/refinement/refinement.h, ClusterLink). An end's surfaces send
// toward a direction w the intensity I(w) = (1/pi) sum_i B_i A_i max(0, n_i . w); a cluster keeps it
// as six sums of B_i A_i n_i, one per signed axis the normals lie nearest, which is exact wherever the
// normals of one sixth all face w alike (every surface of a box-like scene). A surface at distance d in
// direction w from the other end's centroid receives the irradiance V I(w) max(0, -n . w) / d^2, with I
// taken toward the centroid of the receiving end (the ends are far apart, so it changes little within
// it): an element end takes it at its centroid, a cluster end at each of its patches'.
#pragma once

#include <array>
#include <vector>

#include "solver/hierarchy/cluster_tree.h"
#include "solver/refinement/refinement.h"

namespace penumbra {

class ClusterTransfer {
 public:
  // Needs Element::index set (index_elements) and kept while it lives.
  ClusterTransfer(const Hierarchy& hierarchy, const ClusterTree& tree, const std::vector<ClusterLink>& links,
                  std::size_t element_count);

  bool empty() const { return links_ == 0; }
  // Per element, by Element::index: the irradiance its cluster links bring, a patch's clusters' at its
  // root, given every element's radiosity (channels 1 or 3).
  std::vector<Rgb> irradiance(const std::vector<Rgb>& element_radiosity, int channels) const;
  // Per element: the form factors its cluster links add up to (the irradiance where every B is 1).
  std::vector<double> form_factor_sums() const;

 private:
  struct Incoming {
    LinkEnd source;
    Vec3 source_centroid;    // where its light comes from, held here: the sweeps read it for every patch
    float visible_fraction;
  };
  // Per signed axis (6) and channel (3): the sum of B A n, in single precision (a million patches make
  // two million nodes).
  using Intensity = std::array<glm::vec3, 18>;
  Vec3 centroid_of(const LinkEnd& end) const;

  const Hierarchy& hierarchy_;
  const Scene& scene_;
  const ClusterTree& tree_;
  std::size_t links_;
  std::size_t element_count_;
  // Links into cluster node n: [node_begin_[n], node_begin_[n + 1]) of node_incoming_; likewise into
  // elements, by index, for the elements that are ends.
  std::vector<std::size_t> node_begin_, element_begin_;
  std::vector<Incoming> node_incoming_, element_incoming_;
  std::vector<const Element*> receiving_elements_;  // elements that are ends of a link, once each
  mutable std::vector<Intensity> intensity_;          // per node, refilled by each irradiance()
};

}  // namespace penumbra

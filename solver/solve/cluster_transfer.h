// Light along cluster links (solver/refinement/refinement.h, ClusterLink). A node's surfaces send
// toward a direction w the intensity I(w) = (1/pi) sum_i B_i A_i max(0, n_i . w); it is kept per node
// as six sums of B_i A_i n_i, one per signed axis the normals lie nearest, which is exact wherever the
// normals of one sixth all face w alike (every surface of a box-like scene). A patch at distance d in
// direction w from the other end's centroid receives the irradiance V I(w) max(0, -n . w) / d^2, with I
// taken toward the centroid of the receiving end (the ends are far apart, so it changes little within it).
#pragma once

#include <array>
#include <vector>

#include "solver/hierarchy/cluster_tree.h"
#include "solver/refinement/refinement.h"

namespace penumbra {

class ClusterTransfer {
 public:
  ClusterTransfer(const Scene& scene, const ClusterTree& tree, const std::vector<ClusterLink>& links);

  bool empty() const { return links_ == 0; }
  // Per patch: the irradiance its cluster links bring, given every patch's radiosity (channels 1 or 3).
  std::vector<Rgb> irradiance(const std::vector<Rgb>& patch_radiosity, int channels) const;
  // Per patch: the form factors its cluster links add up to (the irradiance where every B is 1).
  std::vector<double> form_factor_sums() const;

 private:
  struct Incoming {
    int source;              // node the light comes from
    float visible_fraction;
  };
  using Intensity = std::array<Vec3, 18>;  // per signed axis (6) and channel (3): sum of B A n

  const Scene& scene_;
  const ClusterTree& tree_;
  std::size_t links_;
  std::vector<std::size_t> incoming_begin_;  // links into node n: [incoming_begin_[n], incoming_begin_[n + 1])
  std::vector<Incoming> incoming_;
};

}  // namespace penumbra

// Smooth radiosity from piecewise-constant leaves: one conforming triangle mesh per scene (no
// T-vertices: leaves are triangulated around the hanging vertices of their neighbours), with a
// radiosity value per vertex. Probes, lightmaps and vertex-colour meshes all read radiosity from it,
// so every output shows the same reconstruction.
#pragma once

#include <array>
#include <optional>
#include <vector>

#include "solver/reconstruction/leaf.h"
#include "solver/scene/scene.h"

namespace penumbra {

struct ConformingMesh {
  std::vector<Vec3> positions;
  std::vector<Rgb> radiosity;                  // per vertex, never negative
  std::vector<int> vertex_patch;               // a patch the vertex lies on (the first one seen)
  std::vector<std::array<int, 3>> triangles;   // counter-clockwise seen from the front
  std::vector<int> triangle_patch;             // the patch each triangle lies on
  std::vector<std::size_t> patch_triangle_begin;  // triangles of patch p: [begin[p], begin[p+1])
};

// Builds the conforming mesh. Vertices are shared (welded) between leaves of one patch, and between
// patches that share input vertices, lie in one plane (normals within ~1 degree) and have the same
// material and object; their radiosity is the area-weighted mean of the leaves that touch them
// (at a corner or along an edge).
ConformingMesh build_conforming_mesh(const Scene& scene, const std::vector<Leaf>& leaves,
                                     const std::vector<std::size_t>& patch_leaf_begin);

// Radiosity at a point of a patch, interpolated linearly over the triangle of the conforming mesh
// that contains it (the nearest triangle of the patch if the point lies just outside).
Rgb radiosity_at(const ConformingMesh& mesh, int patch, const Vec3& point);

// The patch a point lies on: within max_distance of its plane, on the side the given normal faces
// (the normals agree within 60 degrees), inside its outline up to max_distance. The nearest wins.
std::optional<int> locate_patch(const Scene& scene, const Vec3& point, const Vec3& normal,
                                double max_distance);

}  // namespace penumbra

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

// One patch's triangles binned in a uniform grid over the patch's plane, so that radiosity_at reads
// the few triangles of a point's cell instead of all of them. Where the cell cannot vouch for the
// answer a search of every triangle would give, radiosity_at searches them all: values never depend
// on the grid.
struct PatchTriangleGrid {
  Vec3 origin{0.0}, normal{0.0};         // the patch's plane
  Vec3 tangent{0.0}, bitangent{0.0};     // orthonormal axes in it
  Vec2 low{0.0}, cell{1.0};              // the grid's lower corner and cell size, in those axes
  int side = 0;                          // cells per side
  double padding = 0;                    // each triangle is binned into every cell this close to it
  double max_height = 0;                 // points farther from the plane search every triangle
  std::vector<std::size_t> cell_begin;   // triangles of cell i: cell_triangles[cell_begin[i], cell_begin[i+1])
  std::vector<int> cell_triangles;       // increasing within each cell
};

struct ConformingMesh {
  std::vector<Vec3> positions;
  std::vector<Rgb> radiosity;                  // per vertex, never negative
  std::vector<int> vertex_patch;               // a patch the vertex lies on (the first one seen)
  std::vector<std::array<int, 3>> triangles;   // counter-clockwise seen from the front
  std::vector<int> triangle_patch;             // the patch each triangle lies on
  std::vector<std::size_t> patch_triangle_begin;  // triangles of patch p: [begin[p], begin[p+1])
  std::vector<int> patch_grid;                 // grids[patch_grid[p]] bins patch p's triangles; -1 or
                                               // absent: patch p is searched whole
  std::vector<PatchTriangleGrid> grids;        // made by index_patch_triangles from the positions and
                                               // triangles: index again after editing those
};

// Builds the conforming mesh. Vertices are shared (welded) between leaves of one patch, and between
// patches that share input vertices, lie in one plane (normals within ~1 degree) and have the same
// material and object; their radiosity is the area-weighted mean of the leaves that touch them
// (at a corner or along an edge).
ConformingMesh build_conforming_mesh(const Scene& scene, const std::vector<Leaf>& leaves,
                                     const std::vector<std::size_t>& patch_leaf_begin);

// Bins the triangles of every patch that has more than a few into a PatchTriangleGrid, replacing
// any grids the mesh had (build_conforming_mesh calls it; a mesh made by hand may). Throws Error
// when the mesh's triangle ranges do not match the scene's patches.
void index_patch_triangles(const Scene& scene, ConformingMesh& mesh);

// Radiosity at a point of a patch, interpolated linearly over the triangle of the conforming mesh
// that contains it (the nearest triangle of the patch if the point lies just outside): the first
// such triangle in the mesh's order, with or without grids.
Rgb radiosity_at(const ConformingMesh& mesh, int patch, const Vec3& point);

// The patch a point lies on: within max_distance of its plane, on the side the given normal faces
// (the normals agree within 60 degrees), inside its outline up to max_distance. The nearest wins.
std::optional<int> locate_patch(const Scene& scene, const Vec3& point, const Vec3& normal,
                                double max_distance);

}  // namespace penumbra

// Vertex-colour meshes of the conforming triangulation: binary PLY and glTF 2.0, one mesh per object.
#pragma once

#include <filesystem>

#include "solver/solution.h"

namespace penumbra {

// Display colour is radiosity B x exposure: what Blender shows for an Emission shader of strength 1
// and that colour (shared/reference-data.md), so imported colours reproduce the bake as is.

// Binary little-endian PLY: x y z, linear float radiosity r g b, 8-bit display colour (sRGB-encoded,
// clamped), faces as vertex lists; one file for the whole scene.
void write_ply(const Solution& solution, const std::filesystem::path& file, double exposure = 1);

// glTF 2.0 (.gltf with embedded buffer): one mesh and node per object, named after it, COLOR_0 as
// linear float RGB display colour, a material per object carrying Kd as baseColorFactor.
void write_gltf(const Solution& solution, const std::filesystem::path& file, double exposure = 1);

// Throws NumericalError unless every position and radiosity is finite, the arrays agree in length and
// every triangle names existing vertices: each writer of the mesh checks it before writing anything.
void check_mesh_values(const ConformingMesh& mesh);

}  // namespace penumbra

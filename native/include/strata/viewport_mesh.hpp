// Strata core: a layer mesh expanded per triangle corner for the GPU layer view.
//
// The viewport draws each layer with Blender's gpu module, one vertex per triangle corner (a
// corner carries its loop's normal, UV and tangent, so vertices cannot be shared). Python must
// not loop over corners, so the expansion is done here, once per mesh change.
//
// Output, all float32, 3 corners per triangle, triangles grouped by material (stable: within a
// material the source order is kept, so submission order inside one draw call is the mesh's):
//   positions  corners * 3   world space, as given
//   normals    corners * 3   loop normals, or the face normal when the mesh has none
//   uvs        corners * 2   active UV map, zeros when none
//   tangents   corners * 4   xyz + bitangent sign. With loop tangents: the loop's xyz and, on all
//                            three corners, the sign of the triangle's first corner; without: the
//                            triangle's d position / d u and its uv-winding sign on all three
//                            corners (flat), zeros without UVs. This is exactly what the CPU
//                            renderer uses (native/src/render/material.cpp, shade_fragment).
//   material_first / material_count: triangles of material m are [first, first + count)
// Material indices past the last slot use the last one, as Blender does.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "strata/mesh.hpp"
#include "strata/status.hpp"

namespace strata {

struct CornerMesh {
  std::vector<float> positions, normals, uvs, tangents;
  std::vector<uint32_t> material_first, material_count;  // in triangles, one entry per material
  bool has_uvs = false;
};

// expands `mesh` (validated here first); refuses meshes whose corner arrays would not fit
Status expand_corners(const MeshView& mesh, CornerMesh& out);

}  // namespace strata

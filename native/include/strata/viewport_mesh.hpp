// Strata core: a layer mesh as an indexed vertex buffer for the GPU layer view.
//
// The viewport draws each layer with Blender's gpu module. A triangle corner carries its loop's
// normal, UV and (with a normal map) tangent; corners of one vertex whose attributes are equal to
// the bit share one GPU vertex, the others get a vertex each. A smooth, UV-mapped scan so needs
// about one vertex per two triangles, where one vertex per corner needs six: the vertex stage runs
// a sixth as often (llvmpipe shades vertices on one thread) and the buffers take a quarter of the
// memory. The GPU draws exactly the attributes a per-corner buffer would give it. Python must not
// loop over corners, so this is done here, once per mesh change.
//
// Output (all float32 but the indices), vertices numbered in the order the triangles first use
// them (the vertex cache's order):
//   positions  vertices * 3   world space, as given
//   normals    vertices * 3   loop normals, or the face normal when the mesh has none
//   uvs        vertices * 2   active UV map, zeros when none
//   tangents   vertices * 4   xyz + bitangent sign, only `with_tangents` (zeros otherwise: the
//                             shaders read them only with a normal map). With loop tangents: the
//                             loop's xyz and the sign of the triangle's first corner; without: the
//                             triangle's d position / d u and its uv-winding sign (flat, so a
//                             normal-mapped layer without loop tangents shares no vertices), zeros
//                             without UVs. This is exactly what the CPU renderer uses
//                             (native/src/render/material.cpp, shade_fragment).
//   indices    triangles * 3  uint32, triangles grouped by material (stable: within a material the
//                             source order is kept, so submission order inside one draw call is
//                             the mesh's)
//   material_first / material_count: triangles of material m are [first, first + count)
// Material indices past the last slot use the last one, as Blender does.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "strata/mesh.hpp"
#include "strata/status.hpp"

namespace strata {

struct ViewportMesh {
  std::vector<float> positions, normals, uvs, tangents;
  std::vector<uint32_t> indices;
  std::vector<uint32_t> material_first, material_count;  // in triangles, one entry per material
  bool has_uvs = false;
  std::size_t vertex_count() const { return positions.size() / 3; }
};

// builds the layer view's buffers of `mesh` (validated here first); refuses meshes whose buffers
// would not fit one GPU batch
Status build_viewport_mesh(const MeshView& mesh, bool with_tangents, ViewportMesh& out);

}  // namespace strata

// Strata core: Blender's polygon mesh -> the world-space triangle MeshView data.
//
// Reading loop triangles and split normals through Python is the slow part of gathering a
// mesh (foreach_get copies item by item), so the bridge reads only the polygon arrays that
// Blender stores and this does the rest: world transform, triangulation exactly as Blender's
// loop triangles for triangles and quads ((0,1,2), (0,2,3)), ear clipping for n-gons, and the
// corner normals (smooth faces: vertex normal, flat faces: face normal; or Blender's own corner
// normals when given). A negative-determinant matrix (a mirrored object) flips the winding so
// triangles stay counter-clockwise seen from outside.
#pragma once

#include <cstdint>
#include <vector>

#include "strata/status.hpp"

namespace strata {

struct PolygonMeshView {
  const float* positions = nullptr;  // local space, 3 per vertex
  std::size_t vertex_count = 0;
  const int32_t* loop_vertices = nullptr;  // vertex of each loop
  std::size_t loop_count = 0;
  const int32_t* face_loop_starts = nullptr;  // first loop of each face
  const int32_t* face_loop_totals = nullptr;  // loops of each face (>= 3)
  std::size_t face_count = 0;
  const int32_t* face_materials = nullptr;  // may be null (all 0)
  int32_t material_count = 1;               // face_materials are clamped to [0, material_count)
  const uint8_t* face_smooth = nullptr;     // may be null (all smooth)
  const float* vertex_normals = nullptr;    // local space, 3 per vertex; may be null (computed)
  const float* face_normals = nullptr;      // local space, 3 per face; may be null (computed)
  const float* corner_normals = nullptr;    // local space, 3 per loop; overrides the two above
  const float* matrix = nullptr;            // 16 floats row-major, local -> world; null = identity
};

struct PreparedMesh {
  std::vector<float> positions;        // world space, 3 per vertex
  std::vector<int32_t> tri_vertices;   // 3 per triangle
  std::vector<int32_t> tri_loops;      // 3 per triangle
  std::vector<int32_t> tri_materials;  // 1 per triangle
  std::vector<float> loop_normals;     // world space, unit length, 3 per loop (empty if !want_normals)
};

Status prepare_mesh(const PolygonMeshView& mesh, bool want_normals, PreparedMesh& out);

}  // namespace strata

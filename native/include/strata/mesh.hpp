// Strata core: the mesh data Blender already has, borrowed without copying.
//
// The add-on reads an evaluated, world-space mesh with foreach_get into flat buffers:
//   positions      float32[vertex_count * 3]   mesh.vertices "co" (world space, scene units)
//   tri_vertices   int32[triangle_count * 3]   mesh.loop_triangles "vertices"
//   tri_loops      int32[triangle_count * 3]   mesh.loop_triangles "loops"   (may be null:
//                                              then corner c of triangle t is loop 3t+c)
//   loop_uvs       float32[loop_count * 2]     active UV map "uv"            (may be null)
//   loop_normals   float32[loop_count * 3]     split/corner normals          (may be null)
//   loop_tangents  float32[loop_count * 4]     tangent xyz + bitangent sign  (may be null)
//   tri_materials  int32[triangle_count]       loop_triangles "material_index" (may be null)
// Triangles are counter-clockwise seen from outside (Blender's convention). UV v = 0 is the
// bottom row of the image, as Blender stores it. All indices were checked by validate().
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "strata/status.hpp"

namespace strata {

struct MeshView {
  const float* positions = nullptr;
  std::size_t vertex_count = 0;
  const int32_t* tri_vertices = nullptr;
  std::size_t triangle_count = 0;
  const int32_t* tri_loops = nullptr;
  std::size_t loop_count = 0;  // length of the loop_* arrays (in loops, not floats)
  const float* loop_uvs = nullptr;
  const float* loop_normals = nullptr;
  const float* loop_tangents = nullptr;
  const int32_t* tri_materials = nullptr;
  int32_t material_count = 0;  // tri_materials values must be < this (0: any value >= 0)

  std::size_t loop(std::size_t tri, int corner) const {
    return tri_loops ? static_cast<std::size_t>(tri_loops[tri * 3 + corner]) : tri * 3 + corner;
  }
  std::size_t vertex(std::size_t tri, int corner) const {
    return static_cast<std::size_t>(tri_vertices[tri * 3 + corner]);
  }
  const float* position(std::size_t vertex_index) const { return positions + vertex_index * 3; }
  bool has_uvs() const { return loop_uvs != nullptr; }
  bool has_normals() const { return loop_normals != nullptr; }
  bool has_tangents() const { return loop_tangents != nullptr; }

  // checks every index against its array (vertices, loops, materials) and that loop arrays
  // are present when tri_loops is absent (then loop_count must be >= 3 * triangle_count);
  // `what` names the mesh in messages (e.g. "layer 'Core'")
  Status validate(const std::string& what = "mesh") const;
};

struct MeshCheck {
  std::size_t vertex_count = 0;
  std::size_t triangle_count = 0;
  std::size_t loop_count = 0;
  std::size_t degenerate_triangles = 0;  // zero area, repeated vertex, or non-finite corner
  std::size_t non_finite_values = 0;     // NaN/Inf among positions, uvs, normals, tangents
  std::array<float, 3> bbox_min{0, 0, 0};  // over finite vertices used by triangles
  std::array<float, 3> bbox_max{0, 0, 0};  // (all zero when there is none)
  bool has_uvs = false, has_normals = false, has_tangents = false, has_materials = false;
};

// validates the mesh, then measures it; never fails on finite/non-finite data itself
Status check_mesh(const MeshView& mesh, MeshCheck& out);

}  // namespace strata

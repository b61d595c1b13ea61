// Per-corner expansion of a layer mesh for the GPU layer view (see strata/viewport_mesh.hpp).
// Keep the tangent rule in sync with shade_fragment in native/src/render/material.cpp: the viewport
// and the CPU renderer must shade the same tangent frame.
#include "strata/viewport_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "strata/limits.hpp"

namespace strata {
namespace {

struct V3 {
  float x, y, z;
};
V3 sub(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
V3 scale(V3 a, float s) { return {a.x * s, a.y * s, a.z * s}; }
V3 cross(V3 a, V3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
float dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
V3 normalize(V3 a) {
  const float len = std::sqrt(dot(a, a));
  return len > 0 ? scale(a, 1.0f / len) : V3{0, 0, 1};
}
V3 load(const float* p) { return {p[0], p[1], p[2]}; }
void store(float* p, V3 v) {
  p[0] = v.x;
  p[1] = v.y;
  p[2] = v.z;
}

}  // namespace

Status expand_corners(const MeshView& mesh, CornerMesh& out) {
  out = CornerMesh{};
  STRATA_TRY(mesh.validate("mesh"));
  const std::size_t tris = mesh.triangle_count;
  // 16 floats per corner, 3 corners per triangle: stay far below size_t and uint32 limits
  if (tris > std::size_t(std::numeric_limits<uint32_t>::max()) / 3 / 16)
    return Status::invalid("mesh: " + std::to_string(tris) + " triangles are too many for one GPU batch");

  // material of each triangle, clamped to the slots; counting sort keeps source order per material
  // one counter per slot is allocated: an index near 2^31 must not ask for gigabytes (or overflow)
  int32_t materials = std::max<int32_t>(mesh.material_count, 1);
  if (mesh.material_count <= 0 && mesh.tri_materials)
    for (std::size_t t = 0; t < tris; ++t) materials = std::max(materials, std::min(mesh.tri_materials[t], max_materials) + 1);
  if (materials > max_materials)
    return Status::invalid("mesh: " + std::to_string(materials) + " material slots are more than Blender's " +
                           std::to_string(max_materials));
  const auto material_of = [&](std::size_t t) -> std::size_t {
    if (!mesh.tri_materials) return 0;
    return std::size_t(std::clamp<int32_t>(mesh.tri_materials[t], 0, materials - 1));
  };
  out.material_count.assign(std::size_t(materials), 0);
  for (std::size_t t = 0; t < tris; ++t) ++out.material_count[material_of(t)];
  out.material_first.assign(std::size_t(materials), 0);
  for (std::size_t m = 1; m < out.material_first.size(); ++m)
    out.material_first[m] = out.material_first[m - 1] + out.material_count[m - 1];
  std::vector<uint32_t> next = out.material_first;

  const std::size_t corners = tris * 3;
  out.positions.resize(corners * 3);
  out.normals.resize(corners * 3);
  out.uvs.assign(corners * 2, 0.0f);
  out.tangents.assign(corners * 4, 0.0f);
  out.has_uvs = mesh.loop_uvs != nullptr;

  for (std::size_t t = 0; t < tris; ++t) {
    const std::size_t slot = next[material_of(t)]++;
    const std::size_t loops[3] = {mesh.loop(t, 0), mesh.loop(t, 1), mesh.loop(t, 2)};
    const V3 p[3] = {load(mesh.position(mesh.vertex(t, 0))), load(mesh.position(mesh.vertex(t, 1))),
                     load(mesh.position(mesh.vertex(t, 2)))};
    const V3 face_normal = normalize(cross(sub(p[1], p[0]), sub(p[2], p[0])));

    V3 flat_tangent{0, 0, 0};
    float sign = 1.0f;
    if (mesh.loop_tangents) {
      sign = mesh.loop_tangents[loops[0] * 4 + 3];
    } else if (mesh.loop_uvs) {
      const float* u0 = mesh.loop_uvs + loops[0] * 2;
      const float* u1 = mesh.loop_uvs + loops[1] * 2;
      const float* u2 = mesh.loop_uvs + loops[2] * 2;
      const float du1 = u1[0] - u0[0], dv1 = u1[1] - u0[1], du2 = u2[0] - u0[0], dv2 = u2[1] - u0[1];
      const float det = du1 * dv2 - du2 * dv1;
      const V3 e1 = sub(p[1], p[0]), e2 = sub(p[2], p[0]);
      const float s = det < 0 ? -1.0f : 1.0f;
      flat_tangent = scale(sub(scale(e1, dv2), scale(e2, dv1)), s);
      const V3 bitangent = scale(sub(scale(e2, du1), scale(e1, du2)), s);
      sign = dot(cross(face_normal, flat_tangent), bitangent) < 0 ? -1.0f : 1.0f;
    }

    for (int c = 0; c < 3; ++c) {
      const std::size_t k = slot * 3 + std::size_t(c);
      store(out.positions.data() + k * 3, p[c]);
      store(out.normals.data() + k * 3, mesh.loop_normals ? load(mesh.loop_normals + loops[c] * 3) : face_normal);
      if (mesh.loop_uvs) {
        out.uvs[k * 2] = mesh.loop_uvs[loops[c] * 2];
        out.uvs[k * 2 + 1] = mesh.loop_uvs[loops[c] * 2 + 1];
      }
      float* tangent = out.tangents.data() + k * 4;
      store(tangent, mesh.loop_tangents ? load(mesh.loop_tangents + loops[c] * 4) : flat_tangent);
      tangent[3] = sign;
    }
  }
  return {};
}

}  // namespace strata

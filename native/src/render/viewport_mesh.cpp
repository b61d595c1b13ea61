// The layer view's indexed vertex buffers of a layer mesh (see strata/viewport_mesh.hpp).
// Keep the tangent rule in sync with shade_fragment in native/src/render/material.cpp: the viewport
// and the CPU renderer must shade the same tangent frame.
#include "strata/viewport_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "strata/limits.hpp"
#include "strata/workers.hpp"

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

// what one corner gives its vertex besides the position: normal (3), uv (2), tangent (4)
struct CornerRecord {
  float values[9];
  bool operator==(const CornerRecord& other) const { return std::memcmp(values, other.values, sizeof values) == 0; }
};

// a vertex keeps at most this many distinct corner records for sharing; corners past them get a
// vertex each (still exact): the work per corner stays bounded whatever a vertex's valence
constexpr int max_shared_variants = 8;

class Corners {
 public:
  Corners(const MeshView& mesh, const std::vector<uint32_t>& triangle_of_slot, bool with_tangents)
      : mesh_(mesh), triangle_of_slot_(triangle_of_slot), with_tangents_(with_tangents) {}

  // the face normals, when the corners need them (no loop normals, or flat tangents): computed once
  // per triangle rather than once per corner and comparison
  bool needs_face_normals() const {
    return !mesh_.loop_normals || (with_tangents_ && !mesh_.loop_tangents && mesh_.loop_uvs);
  }
  void set_face_normals(const std::vector<float>* normals) { face_normals_ = normals; }

  std::size_t triangle(std::size_t corner) const { return triangle_of_slot_[corner / 3]; }
  std::size_t vertex(std::size_t corner) const { return mesh_.vertex(triangle(corner), int(corner % 3)); }

  CornerRecord record(std::size_t corner) const {
    const std::size_t t = triangle(corner);
    const int c = int(corner % 3);
    const std::size_t loops[3] = {mesh_.loop(t, 0), mesh_.loop(t, 1), mesh_.loop(t, 2)};
    CornerRecord r{};
    const V3 face_normal = face_normals_ ? load(face_normals_->data() + t * 3) : V3{0, 0, 1};
    store(r.values, mesh_.loop_normals ? load(mesh_.loop_normals + loops[c] * 3) : face_normal);
    if (mesh_.loop_uvs) {
      r.values[3] = mesh_.loop_uvs[loops[c] * 2];
      r.values[4] = mesh_.loop_uvs[loops[c] * 2 + 1];
    }
    if (!with_tangents_) return r;
    float* tangent = r.values + 5;
    if (mesh_.loop_tangents) {
      store(tangent, load(mesh_.loop_tangents + loops[c] * 4));
      tangent[3] = mesh_.loop_tangents[loops[0] * 4 + 3];
    } else if (mesh_.loop_uvs) {
      const float* u0 = mesh_.loop_uvs + loops[0] * 2;
      const float* u1 = mesh_.loop_uvs + loops[1] * 2;
      const float* u2 = mesh_.loop_uvs + loops[2] * 2;
      const float du1 = u1[0] - u0[0], dv1 = u1[1] - u0[1], du2 = u2[0] - u0[0], dv2 = u2[1] - u0[1];
      const float det = du1 * dv2 - du2 * dv1;
      const V3 p[3] = {load(mesh_.position(mesh_.vertex(t, 0))), load(mesh_.position(mesh_.vertex(t, 1))),
                       load(mesh_.position(mesh_.vertex(t, 2)))};
      const V3 e1 = sub(p[1], p[0]), e2 = sub(p[2], p[0]);
      const float s = det < 0 ? -1.0f : 1.0f;
      const V3 flat_tangent = scale(sub(scale(e1, dv2), scale(e2, dv1)), s);
      const V3 bitangent = scale(sub(scale(e2, du1), scale(e1, du2)), s);
      store(tangent, flat_tangent);
      tangent[3] = dot(cross(face_normal, flat_tangent), bitangent) < 0 ? -1.0f : 1.0f;
    } else {
      tangent[3] = 1.0f;
    }
    return r;
  }

 private:
  const MeshView& mesh_;
  const std::vector<uint32_t>& triangle_of_slot_;
  bool with_tangents_;
  const std::vector<float>* face_normals_ = nullptr;  // per source triangle
};

}  // namespace

Status build_viewport_mesh(const MeshView& mesh, bool with_tangents, ViewportMesh& out) {
  out = ViewportMesh{};
  STRATA_TRY(mesh.validate("mesh"));
  const std::size_t tris = mesh.triangle_count;
  // corners are numbered in uint32 (the index buffer)
  if (tris > std::size_t(std::numeric_limits<uint32_t>::max()) / 3)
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

  return guarded("building the layer view's buffers", [&]() -> Status {
    out.material_count.assign(std::size_t(materials), 0);
    for (std::size_t t = 0; t < tris; ++t) ++out.material_count[material_of(t)];
    out.material_first.assign(std::size_t(materials), 0);
    for (std::size_t m = 1; m < out.material_first.size(); ++m)
      out.material_first[m] = out.material_first[m - 1] + out.material_count[m - 1];
    std::vector<uint32_t> triangle_of_slot;
    resize_or_throw(triangle_of_slot, tris);
    {
      std::vector<uint32_t> next = out.material_first;
      for (std::size_t t = 0; t < tris; ++t) triangle_of_slot[next[material_of(t)]++] = uint32_t(t);
    }
    Corners corners(mesh, triangle_of_slot, with_tangents);
    const std::size_t corner_count = tris * 3;
    constexpr std::size_t triangles_per_item = 1 << 16;
    std::vector<float> face_normals;
    if (corners.needs_face_normals()) {
      resize_or_throw(face_normals, tris * 3);
      STRATA_TRY(parallel_for("building the layer view's buffers", (tris + triangles_per_item - 1) / triangles_per_item,
                              0, [&](std::size_t item, int) -> Status {
                                const std::size_t end = std::min(tris, (item + 1) * triangles_per_item);
                                for (std::size_t t = item * triangles_per_item; t < end; ++t) {
                                  const V3 p0 = load(mesh.position(mesh.vertex(t, 0)));
                                  const V3 p1 = load(mesh.position(mesh.vertex(t, 1)));
                                  const V3 p2 = load(mesh.position(mesh.vertex(t, 2)));
                                  store(face_normals.data() + t * 3, normalize(cross(sub(p1, p0), sub(p2, p0))));
                                }
                                return {};
                              }));
      corners.set_face_normals(&face_normals);
    }

    // the corners of each vertex, in corner order (counting sort by vertex)
    std::vector<uint32_t> first_corner, corners_by_vertex;
    resize_or_throw(first_corner, mesh.vertex_count + 1);
    resize_or_throw(corners_by_vertex, corner_count);
    std::fill(first_corner.begin(), first_corner.end(), 0u);
    for (std::size_t k = 0; k < corner_count; ++k) ++first_corner[corners.vertex(k) + 1];
    for (std::size_t v = 0; v < mesh.vertex_count; ++v) first_corner[v + 1] += first_corner[v];
    {
      std::vector<uint32_t> next(first_corner.begin(), first_corner.end() - 1);
      for (std::size_t k = 0; k < corner_count; ++k) corners_by_vertex[next[corners.vertex(k)]++] = uint32_t(k);
    }

    // each corner's representative: the first earlier corner of its vertex with an equal record
    // (itself when none); the representatives become the vertices
    std::vector<uint32_t>& representative = out.indices;
    resize_or_throw(representative, corner_count);
    constexpr std::size_t vertices_per_item = 1 << 15;
    STRATA_TRY(parallel_for(
        "building the layer view's buffers", (mesh.vertex_count + vertices_per_item - 1) / vertices_per_item, 0,
        [&](std::size_t item, int) -> Status {
          const std::size_t end = std::min(mesh.vertex_count, (item + 1) * vertices_per_item);
          for (std::size_t v = item * vertices_per_item; v < end; ++v) {
            CornerRecord kept[max_shared_variants];
            uint32_t kept_corner[max_shared_variants];
            int variants = 0;
            for (uint32_t i = first_corner[v]; i < first_corner[v + 1]; ++i) {
              const uint32_t k = corners_by_vertex[i];
              const CornerRecord r = corners.record(k);
              uint32_t rep = k;
              for (int j = 0; j < variants; ++j)
                if (kept[j] == r) {
                  rep = kept_corner[j];
                  break;
                }
              if (rep == k && variants < max_shared_variants) {
                kept[variants] = r;
                kept_corner[variants++] = k;
              }
              representative[k] = rep;
            }
          }
          return {};
        }));
    std::vector<uint32_t>().swap(corners_by_vertex);
    std::vector<uint32_t>().swap(first_corner);

    // number the vertices in first use; a representative is never after its corners, so one pass
    // turns representatives into indices in place
    std::size_t vertices = 0;
    for (std::size_t k = 0; k < corner_count; ++k) vertices += representative[k] == k;
    resize_or_throw(out.positions, vertices * 3);
    resize_or_throw(out.normals, vertices * 3);
    resize_or_throw(out.uvs, vertices * 2);
    resize_or_throw(out.tangents, vertices * 4);
    out.has_uvs = mesh.loop_uvs != nullptr;
    uint32_t next_vertex = 0;
    for (std::size_t k = 0; k < corner_count; ++k) {
      const uint32_t rep = representative[k];
      if (rep != k) {
        representative[k] = representative[rep];
        continue;
      }
      const std::size_t n = next_vertex;
      const CornerRecord r = corners.record(k);
      store(out.positions.data() + n * 3, load(mesh.position(corners.vertex(k))));
      std::memcpy(out.normals.data() + n * 3, r.values, 3 * sizeof(float));
      std::memcpy(out.uvs.data() + n * 2, r.values + 3, 2 * sizeof(float));
      std::memcpy(out.tangents.data() + n * 4, r.values + 5, 4 * sizeof(float));
      representative[k] = next_vertex++;
    }
    return {};
  });
}

}  // namespace strata

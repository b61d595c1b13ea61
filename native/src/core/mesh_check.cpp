// Mesh validation and measurement: the first thing every entry point does with a mesh.
#include <algorithm>
#include <cmath>
#include <limits>

#include "strata/limits.hpp"
#include "strata/mesh.hpp"

namespace strata {
namespace {

std::size_t count_non_finite(const float* values, std::size_t count) {
  if (!values) return 0;
  std::size_t bad = 0;
  for (std::size_t i = 0; i < count; ++i) bad += std::isfinite(values[i]) ? 0 : 1;
  return bad;
}

bool finite3(const float* p) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); }

// a triangle is degenerate when its height is below float precision of its longest edge
bool is_degenerate(const float* a, const float* b, const float* c) {
  const double ab[3] = {double(b[0]) - a[0], double(b[1]) - a[1], double(b[2]) - a[2]};
  const double ac[3] = {double(c[0]) - a[0], double(c[1]) - a[1], double(c[2]) - a[2]};
  const double bc[3] = {double(c[0]) - b[0], double(c[1]) - b[1], double(c[2]) - b[2]};
  const double cross[3] = {ab[1] * ac[2] - ab[2] * ac[1], ab[2] * ac[0] - ab[0] * ac[2],
                           ab[0] * ac[1] - ab[1] * ac[0]};
  const double twice_area = std::sqrt(cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2]);
  auto len2 = [](const double* v) { return v[0] * v[0] + v[1] * v[1] + v[2] * v[2]; };
  const double longest2 = std::max({len2(ab), len2(ac), len2(bc)});
  return twice_area <= 1e-7 * longest2;
}

}  // namespace

Status MeshView::validate(const std::string& what) const {
  if (vertex_count > 0 && !positions) return Status::invalid(what + ": positions are missing");
  if (triangle_count > 0 && !tri_vertices) return Status::invalid(what + ": triangle indices are missing");
  const bool any_loop_data = loop_uvs || loop_normals || loop_tangents;
  if (!tri_loops && any_loop_data && loop_count < triangle_count * 3)
    return Status::invalid(what + ": per-corner data has " + std::to_string(loop_count) +
                           " corners but " + std::to_string(triangle_count) + " triangles need " +
                           std::to_string(triangle_count * 3) + " (or pass tri_loops)");
  for (std::size_t i = 0; i < triangle_count * 3; ++i) {
    const int32_t v = tri_vertices[i];
    if (v < 0 || static_cast<std::size_t>(v) >= vertex_count)
      return Status::invalid(what + ": triangle " + std::to_string(i / 3) + " uses vertex " +
                             std::to_string(v) + " but there are " + std::to_string(vertex_count) +
                             " vertices");
  }
  // corner indices matter only when there is per-corner data to index (a mesh without UVs and
  // normals may still come with Blender's loop indices)
  if (tri_loops && any_loop_data) {
    for (std::size_t i = 0; i < triangle_count * 3; ++i) {
      const int32_t l = tri_loops[i];
      if (l < 0 || static_cast<std::size_t>(l) >= loop_count)
        return Status::invalid(what + ": triangle " + std::to_string(i / 3) + " uses corner (loop) " +
                               std::to_string(l) + " but there are " + std::to_string(loop_count) +
                               " corners");
    }
  }
  if (tri_materials) {
    for (std::size_t t = 0; t < triangle_count; ++t) {
      const int32_t m = tri_materials[t];
      // (a Blender object has at most max_materials slots: an index near 2^31 would make every
      // consumer that keeps one entry per slot ask for gigabytes)
      if (m >= max_materials)
        return Status::invalid(what + ": triangle " + std::to_string(t) + " has material index " +
                               std::to_string(m) + ", beyond Blender's " + std::to_string(max_materials) +
                               " material slots");
      if (m < 0 || (material_count > 0 && m >= material_count))
        return Status::invalid(what + ": triangle " + std::to_string(t) + " has material index " +
                               std::to_string(m) + " but there are " + std::to_string(material_count) +
                               " materials");
    }
  }
  return {};
}

Status check_mesh(const MeshView& mesh, MeshCheck& out) {
  STRATA_TRY(mesh.validate());
  out = MeshCheck{};
  out.vertex_count = mesh.vertex_count;
  out.triangle_count = mesh.triangle_count;
  out.loop_count = mesh.loop_count;
  out.has_uvs = mesh.has_uvs();
  out.has_normals = mesh.has_normals();
  out.has_tangents = mesh.has_tangents();
  out.has_materials = mesh.tri_materials != nullptr;
  out.non_finite_values = count_non_finite(mesh.positions, mesh.vertex_count * 3) +
                          count_non_finite(mesh.loop_uvs, mesh.loop_count * 2) +
                          count_non_finite(mesh.loop_normals, mesh.loop_count * 3) +
                          count_non_finite(mesh.loop_tangents, mesh.loop_count * 4);

  constexpr float inf = std::numeric_limits<float>::infinity();
  std::array<float, 3> lo{inf, inf, inf}, hi{-inf, -inf, -inf};
  for (std::size_t t = 0; t < mesh.triangle_count; ++t) {
    const std::size_t i0 = mesh.vertex(t, 0), i1 = mesh.vertex(t, 1), i2 = mesh.vertex(t, 2);
    const float* p[3] = {mesh.position(i0), mesh.position(i1), mesh.position(i2)};
    bool finite = true;
    for (const float* q : p) {
      if (!finite3(q)) { finite = false; continue; }
      for (int a = 0; a < 3; ++a) { lo[a] = std::min(lo[a], q[a]); hi[a] = std::max(hi[a], q[a]); }
    }
    if (!finite || i0 == i1 || i1 == i2 || i0 == i2 || is_degenerate(p[0], p[1], p[2]))
      ++out.degenerate_triangles;
  }
  if (lo[0] <= hi[0]) { out.bbox_min = lo; out.bbox_max = hi; }
  return {};
}

}  // namespace strata

// World transform, triangulation and corner normals of a Blender polygon mesh.
#include "strata/mesh_prepare.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace strata {
namespace {

struct Vec3 {
  double x = 0, y = 0, z = 0;
};
double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

Vec3 normalized(const Vec3& v) {
  const double len = std::sqrt(dot(v, v));
  return len > 0 && std::isfinite(len) ? Vec3{v.x / len, v.y / len, v.z / len} : Vec3{0, 0, 1};
}

Vec3 load(const float* p) { return {p[0], p[1], p[2]}; }

// Newell's method: robust for non-planar and concave polygons
Vec3 polygon_normal(const PolygonMeshView& m, std::size_t face) {
  const std::size_t start = static_cast<std::size_t>(m.face_loop_starts[face]);
  const std::size_t n = static_cast<std::size_t>(m.face_loop_totals[face]);
  Vec3 sum;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 a = load(m.positions + 3 * m.loop_vertices[start + i]);
    const Vec3 b = load(m.positions + 3 * m.loop_vertices[start + (i + 1) % n]);
    sum.x += (a.y - b.y) * (a.z + b.z);
    sum.y += (a.z - b.z) * (a.x + b.x);
    sum.z += (a.x - b.x) * (a.y + b.y);
  }
  return normalized(sum);
}

// ear clipping in the polygon's plane; appends triangles as local corner indices
void ear_clip(const PolygonMeshView& m, std::size_t face, const Vec3& normal, std::vector<int>& corners_out) {
  const std::size_t start = static_cast<std::size_t>(m.face_loop_starts[face]);
  const int n = m.face_loop_totals[face];
  // project onto the plane: pick the two axes that the normal is least aligned with
  const double ax = std::abs(normal.x), ay = std::abs(normal.y), az = std::abs(normal.z);
  const int drop = (ax >= ay && ax >= az) ? 0 : (ay >= az ? 1 : 2);
  const double sign = (drop == 0 ? normal.x : drop == 1 ? normal.y : normal.z) >= 0 ? 1.0 : -1.0;
  std::vector<std::pair<double, double>> p(n);
  for (int i = 0; i < n; ++i) {
    const float* v = m.positions + 3 * m.loop_vertices[start + i];
    const double c[3] = {v[0], v[1], v[2]};
    const int u = (drop + 1) % 3, w = (drop + 2) % 3;
    p[i] = {c[u], sign * c[w]};  // counter-clockwise in 2D for a polygon facing +normal
  }
  auto area2 = [&](int a, int b, int c) {
    return (p[b].first - p[a].first) * (p[c].second - p[a].second) -
           (p[b].second - p[a].second) * (p[c].first - p[a].first);
  };
  std::vector<int> ring(n);
  for (int i = 0; i < n; ++i) ring[i] = i;
  int guard = 0;
  while (ring.size() > 3 && guard < n * n) {
    ++guard;
    bool clipped = false;
    const int k = static_cast<int>(ring.size());
    for (int i = 0; i < k; ++i) {
      const int a = ring[(i + k - 1) % k], b = ring[i], c = ring[(i + 1) % k];
      if (area2(a, b, c) <= 0) continue;  // reflex or degenerate corner
      bool contains = false;
      for (int q : ring) {
        if (q == a || q == b || q == c) continue;
        if (area2(a, b, q) >= 0 && area2(b, c, q) >= 0 && area2(c, a, q) >= 0) {
          contains = true;
          break;
        }
      }
      if (contains) continue;
      corners_out.insert(corners_out.end(), {a, b, c});
      ring.erase(ring.begin() + i);
      clipped = true;
      break;
    }
    if (!clipped) break;  // self-intersecting or degenerate polygon: fan the rest
  }
  for (std::size_t i = 1; i + 1 < ring.size(); ++i) corners_out.insert(corners_out.end(), {ring[0], ring[i], ring[i + 1]});
}

}  // namespace

Status prepare_mesh(const PolygonMeshView& m, bool want_normals, PreparedMesh& out) {
  out = PreparedMesh{};
  if (m.vertex_count > 0 && !m.positions) return Status::invalid("mesh: positions are missing");
  if (m.face_count > 0 && (!m.face_loop_starts || !m.face_loop_totals || !m.loop_vertices))
    return Status::invalid("mesh: face loop starts/totals or loop vertices are missing");
  for (std::size_t l = 0; l < m.loop_count; ++l) {
    const int32_t v = m.loop_vertices[l];
    if (v < 0 || static_cast<std::size_t>(v) >= m.vertex_count)
      return Status::invalid("mesh: loop " + std::to_string(l) + " uses vertex " + std::to_string(v) +
                             " but there are " + std::to_string(m.vertex_count) + " vertices");
  }
  std::size_t triangles = 0;
  for (std::size_t f = 0; f < m.face_count; ++f) {
    const int64_t start = m.face_loop_starts[f], total = m.face_loop_totals[f];
    if (total < 3 || start < 0 || start + total > static_cast<int64_t>(m.loop_count))
      return Status::invalid("mesh: face " + std::to_string(f) + " has loops " + std::to_string(start) + ".." +
                             std::to_string(start + total) + " but there are " + std::to_string(m.loop_count) +
                             " loops (and a face needs at least 3)");
    triangles += static_cast<std::size_t>(total - 2);
  }

  // the world matrix, its determinant and the normal matrix (inverse transpose of the 3x3)
  double M[4][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
  if (m.matrix)
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) M[r][c] = m.matrix[r * 4 + c];
  for (const auto& row : M)
    for (double v : row)
      if (!std::isfinite(v)) return Status::invalid("mesh: the object's world matrix has NaN or infinite values");
  const double det = M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) -
                     M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
                     M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]);
  double N[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  if (det != 0) {
    // cofactor matrix = det * inverse transpose; the scale is removed by normalizing
    N[0][0] = M[1][1] * M[2][2] - M[1][2] * M[2][1];
    N[0][1] = M[1][2] * M[2][0] - M[1][0] * M[2][2];
    N[0][2] = M[1][0] * M[2][1] - M[1][1] * M[2][0];
    N[1][0] = M[0][2] * M[2][1] - M[0][1] * M[2][2];
    N[1][1] = M[0][0] * M[2][2] - M[0][2] * M[2][0];
    N[1][2] = M[0][1] * M[2][0] - M[0][0] * M[2][1];
    N[2][0] = M[0][1] * M[1][2] - M[0][2] * M[1][1];
    N[2][1] = M[0][2] * M[1][0] - M[0][0] * M[1][2];
    N[2][2] = M[0][0] * M[1][1] - M[0][1] * M[1][0];
    if (det < 0)
      for (auto& row : N)
        for (double& v : row) v = -v;
  }
  const bool mirrored = det < 0;

  out.positions.resize(m.vertex_count * 3);
  for (std::size_t v = 0; v < m.vertex_count; ++v) {
    const float* p = m.positions + 3 * v;
    for (int r = 0; r < 3; ++r)
      out.positions[3 * v + r] = static_cast<float>(M[r][0] * p[0] + M[r][1] * p[1] + M[r][2] * p[2] + M[r][3]);
  }

  out.tri_vertices.reserve(triangles * 3);
  out.tri_loops.reserve(triangles * 3);
  out.tri_materials.reserve(triangles);
  std::vector<int> corners;
  const int32_t last_material = std::max(m.material_count, 1) - 1;
  for (std::size_t f = 0; f < m.face_count; ++f) {
    const int32_t start = m.face_loop_starts[f], total = m.face_loop_totals[f];
    corners.clear();
    if (total == 3) {
      corners = {0, 1, 2};
    } else if (total == 4) {
      corners = {0, 1, 2, 0, 2, 3};  // Blender's own quad split
    } else {
      ear_clip(m, f, polygon_normal(m, f), corners);
    }
    const int32_t material = m.face_materials ? std::clamp(m.face_materials[f], 0, last_material) : 0;
    for (std::size_t c = 0; c < corners.size(); c += 3) {
      int order[3] = {corners[c], corners[c + 1], corners[c + 2]};
      if (mirrored) std::swap(order[1], order[2]);
      for (int k : order) {
        out.tri_loops.push_back(start + k);
        out.tri_vertices.push_back(m.loop_vertices[start + k]);
      }
      out.tri_materials.push_back(material);
    }
  }

  if (!want_normals) return {};
  auto to_world = [&](const Vec3& n) {
    return normalized({N[0][0] * n.x + N[0][1] * n.y + N[0][2] * n.z, N[1][0] * n.x + N[1][1] * n.y + N[1][2] * n.z,
                       N[2][0] * n.x + N[2][1] * n.y + N[2][2] * n.z});
  };
  out.loop_normals.resize(m.loop_count * 3);
  auto store = [&](std::size_t loop, const Vec3& n) {
    out.loop_normals[3 * loop] = static_cast<float>(n.x);
    out.loop_normals[3 * loop + 1] = static_cast<float>(n.y);
    out.loop_normals[3 * loop + 2] = static_cast<float>(n.z);
  };
  if (m.corner_normals) {
    for (std::size_t l = 0; l < m.loop_count; ++l) store(l, to_world(load(m.corner_normals + 3 * l)));
    return {};
  }
  std::vector<Vec3> face_normals(m.face_count);
  for (std::size_t f = 0; f < m.face_count; ++f)
    face_normals[f] = m.face_normals ? load(m.face_normals + 3 * f) : polygon_normal(m, f);
  std::vector<Vec3> vertex_normals;
  if (!m.vertex_normals) {
    // as Blender does: each face normal weighted by the face's corner angle at the vertex
    vertex_normals.assign(m.vertex_count, Vec3{});
    for (std::size_t f = 0; f < m.face_count; ++f) {
      const int32_t start = m.face_loop_starts[f], n = m.face_loop_totals[f];
      for (int32_t k = 0; k < n; ++k) {
        const int32_t v = m.loop_vertices[start + k];
        const Vec3 p = load(m.positions + 3 * v);
        const Vec3 prev = load(m.positions + 3 * m.loop_vertices[start + (k + n - 1) % n]);
        const Vec3 next = load(m.positions + 3 * m.loop_vertices[start + (k + 1) % n]);
        const Vec3 a = normalized({prev.x - p.x, prev.y - p.y, prev.z - p.z});
        const Vec3 b = normalized({next.x - p.x, next.y - p.y, next.z - p.z});
        const double angle = std::acos(std::clamp(dot(a, b), -1.0, 1.0));
        Vec3& acc = vertex_normals[v];
        acc.x += angle * face_normals[f].x, acc.y += angle * face_normals[f].y, acc.z += angle * face_normals[f].z;
      }
    }
  }
  for (std::size_t f = 0; f < m.face_count; ++f) {
    const bool smooth = !m.face_smooth || m.face_smooth[f] != 0;
    const Vec3 flat = to_world(face_normals[f]);
    for (int32_t k = 0; k < m.face_loop_totals[f]; ++k) {
      const std::size_t loop = static_cast<std::size_t>(m.face_loop_starts[f] + k);
      if (!smooth) {
        store(loop, flat);
        continue;
      }
      const std::size_t v = static_cast<std::size_t>(m.loop_vertices[loop]);
      store(loop, to_world(m.vertex_normals ? load(m.vertex_normals + 3 * v) : vertex_normals[v]));
    }
  }
  return {};
}

}  // namespace strata

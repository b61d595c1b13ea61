// Small meshes for the validation tests, and a simple independent checker (plain doubles, brute
// force) that the CGAL-based results are compared with.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "strata/mesh.hpp"

namespace validate_fixtures {

struct Mesh {
  std::vector<float> positions;
  std::vector<int32_t> tris;
  strata::MeshView view() const {
    strata::MeshView v;
    v.positions = positions.data();
    v.vertex_count = positions.size() / 3;
    v.tri_vertices = tris.data();
    v.triangle_count = tris.size() / 3;
    return v;
  }
  void append(const Mesh& other) {
    const int32_t base = static_cast<int32_t>(positions.size() / 3);
    positions.insert(positions.end(), other.positions.begin(), other.positions.end());
    for (int32_t t : other.tris) tris.push_back(t + base);
  }
  void flip() {
    for (std::size_t t = 0; t + 2 < tris.size(); t += 3) std::swap(tris[t + 1], tris[t + 2]);
  }
  void drop_triangles(std::size_t first, std::size_t count) {
    tris.erase(tris.begin() + first * 3, tris.begin() + (first + count) * 3);
  }
};

// an axis-aligned box, 12 outward (counter-clockwise) triangles
inline Mesh box(float cx, float cy, float cz, float half) {
  Mesh m;
  for (int i = 0; i < 8; ++i) {
    m.positions.push_back(cx + ((i & 1) ? half : -half));
    m.positions.push_back(cy + ((i & 2) ? half : -half));
    m.positions.push_back(cz + ((i & 4) ? half : -half));
  }
  m.tris = {0, 2, 3, 0, 3, 1,   // -z
            4, 5, 7, 4, 7, 6,   // +z
            0, 1, 5, 0, 5, 4,   // -y
            2, 6, 7, 2, 7, 3,   // +y
            0, 4, 6, 0, 6, 2,   // -x
            1, 3, 7, 1, 7, 5};  // +x
  return m;
}

// a UV sphere (shared poles: closed, manifold, outward); `push` moves the +x cap through the
// sphere by that fraction of the radius, a dent that pokes out through the far side (self-intersecting) for push > 2
inline Mesh sphere(double cx, double cy, double cz, double r, int segments, int rings, double push = 0.0,
                   double squash = 1.0) {
  Mesh m;
  const double pi = 3.14159265358979323846;
  auto add = [&](double x, double y, double z) {
    if (push > 0.0 && x > 0.0) x -= push * r * std::pow(x / r, 4.0);
    m.positions.push_back(float(cx + x));
    m.positions.push_back(float(cy + y * squash));
    m.positions.push_back(float(cz + z));
  };
  add(0, 0, r);  // north pole
  for (int i = 1; i < rings; ++i) {
    const double theta = pi * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double phi = 2 * pi * j / segments + 0.1234;  // off the axes: no vertex exactly on a test ray
      add(r * std::sin(theta) * std::cos(phi), r * std::sin(theta) * std::sin(phi), r * std::cos(theta));
    }
  }
  add(0, 0, -r);  // south pole
  const int south = 1 + (rings - 1) * segments;
  auto ring = [&](int i, int j) { return 1 + (i - 1) * segments + (j % segments); };
  for (int j = 0; j < segments; ++j) m.tris.insert(m.tris.end(), {0, ring(1, j), ring(1, j + 1)});
  for (int i = 1; i + 1 < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      m.tris.insert(m.tris.end(), {ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)});
      m.tris.insert(m.tris.end(), {ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)});
    }
  for (int j = 0; j < segments; ++j) m.tris.insert(m.tris.end(), {south, ring(rings - 1, j + 1), ring(rings - 1, j)});
  return m;
}

// --- the independent checker: maps of edges, brute-force pair tests, parity ray casting

struct V3 {
  double x, y, z;
};
inline V3 sub(V3 a, V3 b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
inline V3 cross(V3 a, V3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double dot(V3 a, V3 b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
inline V3 vertex(const Mesh& m, int32_t i) {
  return {m.positions[3 * i], m.positions[3 * i + 1], m.positions[3 * i + 2]};
}

// edges used by exactly one triangle (the mesh's vertices are already unique here)
inline std::size_t naive_border_edges(const Mesh& m) {
  std::map<std::pair<int32_t, int32_t>, int> uses;
  for (std::size_t t = 0; t < m.tris.size(); t += 3)
    for (int c = 0; c < 3; ++c) {
      int32_t a = m.tris[t + c], b = m.tris[t + (c + 1) % 3];
      ++uses[{std::min(a, b), std::max(a, b)}];
    }
  std::size_t border = 0;
  for (const auto& [edge, n] : uses) border += n == 1 ? 1 : 0;
  return border;
}

// Möller–Trumbore: does the closed segment pq cross the triangle abc (strictly inside it)?
inline bool segment_hits_triangle(V3 p, V3 q, V3 a, V3 b, V3 c) {
  const V3 d = sub(q, p), e1 = sub(b, a), e2 = sub(c, a);
  const V3 h = cross(d, e2);
  const double det = dot(e1, h);
  if (std::fabs(det) < 1e-14) return false;
  const V3 s = sub(p, a);
  const double u = dot(s, h) / det;
  if (u < 0 || u > 1) return false;
  const V3 qv = cross(s, e1);
  const double v = dot(d, qv) / det;
  if (v < 0 || u + v > 1) return false;
  const double t = dot(e2, qv) / det;
  return t >= 0 && t <= 1;
}

// pairs of triangles that cross, for meshes in general position (no coplanar neighbours):
// non-adjacent pairs by their edges, pairs sharing a vertex by their opposite edges
inline std::size_t naive_self_intersections(const Mesh& m) {
  const std::size_t n = m.tris.size() / 3;
  std::size_t found = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const int32_t* a = &m.tris[3 * i];
      const int32_t* b = &m.tris[3 * j];
      int shared = 0, ai = -1, bj = -1;
      for (int x = 0; x < 3; ++x)
        for (int y = 0; y < 3; ++y)
          if (a[x] == b[y]) ++shared, ai = x, bj = y;
      if (shared >= 2) continue;
      const V3 A[3] = {vertex(m, a[0]), vertex(m, a[1]), vertex(m, a[2])};
      const V3 B[3] = {vertex(m, b[0]), vertex(m, b[1]), vertex(m, b[2])};
      bool hit = false;
      if (shared == 1) {
        hit = segment_hits_triangle(A[(ai + 1) % 3], A[(ai + 2) % 3], B[0], B[1], B[2]) ||
              segment_hits_triangle(B[(bj + 1) % 3], B[(bj + 2) % 3], A[0], A[1], A[2]);
      } else {
        for (int e = 0; e < 3 && !hit; ++e)
          hit = segment_hits_triangle(A[e], A[(e + 1) % 3], B[0], B[1], B[2]) ||
                segment_hits_triangle(B[e], B[(e + 1) % 3], A[0], A[1], A[2]);
      }
      found += hit ? 1 : 0;
    }
  return found;
}

// parity of crossings along a fixed, skew ray
inline bool naive_inside(const Mesh& m, V3 p) {
  const V3 far = {p.x + 1000.0, p.y + 1.234567, p.z + 0.7654321};
  int crossings = 0;
  for (std::size_t t = 0; t < m.tris.size(); t += 3)
    crossings +=
        segment_hits_triangle(p, far, vertex(m, m.tris[t]), vertex(m, m.tris[t + 1]), vertex(m, m.tris[t + 2])) ? 1 : 0;
  return crossings % 2 == 1;
}

// signed volume: positive for an outward-oriented closed mesh
inline double naive_volume(const Mesh& m) {
  double v = 0;
  for (std::size_t t = 0; t < m.tris.size(); t += 3)
    v += dot(vertex(m, m.tris[t]), cross(vertex(m, m.tris[t + 1]), vertex(m, m.tris[t + 2]))) / 6.0;
  return v;
}

}  // namespace validate_fixtures

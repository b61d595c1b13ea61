// Small closed meshes and helpers shared by the clip, texture-rewrite and export tests.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "strata/clip.hpp"
#include "strata/mesh.hpp"

namespace fixtures {

struct Mesh {
  std::vector<float> positions;
  std::vector<int32_t> tris;
  std::vector<float> uvs;      // per corner (loop = 3t + c)
  std::vector<float> normals;  // per corner
  std::vector<int32_t> materials;

  strata::MeshView view() const {
    strata::MeshView v;
    v.positions = positions.data();
    v.vertex_count = positions.size() / 3;
    v.tri_vertices = tris.data();
    v.triangle_count = tris.size() / 3;
    v.loop_count = tris.size();
    if (!uvs.empty()) v.loop_uvs = uvs.data();
    if (!normals.empty()) v.loop_normals = normals.data();
    if (!materials.empty()) v.tri_materials = materials.data();
    return v;
  }
};

// closed UV sphere, outward (counter-clockwise seen from outside), equirectangular UVs in
// [0,1]^2 with a seam (the seam's corners carry u = 1, its vertices are shared)
inline Mesh uv_sphere(int segments, int rings, float radius, std::array<float, 3> centre = {0, 0, 0}) {
  Mesh m;
  const double pi = 3.14159265358979323846;
  auto vid = [&](int ring, int seg) {  // ring 1..rings-1, seg 0..segments-1
    return 2 + (ring - 1) * segments + (seg % segments);
  };
  m.positions.insert(m.positions.end(), {centre[0], centre[1], centre[2] + radius});  // north pole
  m.positions.insert(m.positions.end(), {centre[0], centre[1], centre[2] - radius});  // south pole
  for (int r = 1; r < rings; ++r) {
    const double theta = pi * r / rings;
    for (int s = 0; s < segments; ++s) {
      const double phi = 2 * pi * s / segments;
      m.positions.push_back(centre[0] + float(radius * std::sin(theta) * std::cos(phi)));
      m.positions.push_back(centre[1] + float(radius * std::sin(theta) * std::sin(phi)));
      m.positions.push_back(centre[2] + float(radius * std::cos(theta)));
    }
  }
  auto corner = [&](int v, double u, double vv) {
    m.tris.push_back(v);
    m.uvs.push_back(float(u));
    m.uvs.push_back(float(vv));
    const float* p = &m.positions[std::size_t(v) * 3];
    const float n[3] = {p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]};
    const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (float c : n) m.normals.push_back(c / len);
  };
  for (int s = 0; s < segments; ++s) {
    const double u0 = double(s) / segments, u1 = double(s + 1) / segments;
    // north cap
    corner(0, (u0 + u1) / 2, 1.0);
    corner(vid(1, s), u0, 1.0 - 1.0 / rings);
    corner(vid(1, s + 1), u1, 1.0 - 1.0 / rings);
    for (int r = 1; r + 1 < rings; ++r) {
      const double va = 1.0 - double(r) / rings, vb = 1.0 - double(r + 1) / rings;
      corner(vid(r, s), u0, va);
      corner(vid(r + 1, s), u0, vb);
      corner(vid(r + 1, s + 1), u1, vb);
      corner(vid(r, s), u0, va);
      corner(vid(r + 1, s + 1), u1, vb);
      corner(vid(r, s + 1), u1, va);
    }
    // south cap
    corner(1, (u0 + u1) / 2, 0.0);
    corner(vid(rings - 1, s + 1), u1, 1.0 / rings);
    corner(vid(rings - 1, s), u0, 1.0 / rings);
  }
  m.materials.assign(m.tris.size() / 3, 0);
  return m;
}

// closed axis-aligned box [lo, hi]^3 with an n x n grid on each face, shared vertices
inline Mesh grid_cube(int n, float lo, float hi) {
  Mesh m;
  std::vector<std::array<float, 3>> verts;
  auto find_or_add = [&](std::array<float, 3> p) {
    for (std::size_t i = 0; i < verts.size(); ++i)
      if (verts[i] == p) return int32_t(i);
    verts.push_back(p);
    return int32_t(verts.size() - 1);
  };
  // each face: origin + s*U + t*V, normal U x V outward
  struct Face { std::array<float, 3> o, u, v; };
  const float d = hi - lo;
  const Face faces[6] = {
      {{hi, lo, lo}, {0, d, 0}, {0, 0, d}},  // +x
      {{lo, lo, lo}, {0, 0, d}, {0, d, 0}},  // -x
      {{lo, hi, lo}, {0, 0, d}, {d, 0, 0}},  // +y
      {{lo, lo, lo}, {d, 0, 0}, {0, 0, d}},  // -y
      {{lo, lo, hi}, {d, 0, 0}, {0, d, 0}},  // +z
      {{lo, lo, lo}, {0, d, 0}, {d, 0, 0}},  // -z
  };
  for (int f = 0; f < 6; ++f) {
    const Face& F = faces[f];
    auto at = [&](int i, int j) {
      std::array<float, 3> p;
      for (int k = 0; k < 3; ++k) {
        const float a = F.o[k] + F.u[k] * float(i) / float(n) + F.v[k] * float(j) / float(n);
        p[k] = a;
      }
      return find_or_add(p);
    };
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const int32_t a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), e = at(i, j + 1);
        const float u0 = (f + float(i) / n) / 6.0f, u1 = (f + float(i + 1) / n) / 6.0f;
        const float v0 = float(j) / n, v1 = float(j + 1) / n;
        const int32_t quad[6] = {a, b, c, a, c, e};
        const float quv[12] = {u0, v0, u1, v0, u1, v1, u0, v0, u1, v1, u0, v1};
        for (int k = 0; k < 6; ++k) {
          m.tris.push_back(quad[k]);
          m.uvs.push_back(quv[k * 2]);
          m.uvs.push_back(quv[k * 2 + 1]);
        }
      }
  }
  for (const auto& p : verts) m.positions.insert(m.positions.end(), p.begin(), p.end());
  m.materials.assign(m.tris.size() / 3, 0);
  return m;
}

// row-major 4x4 of translate * rotate(z, angle) * rotate(x, tilt) * scale(sx, sy, sz)
inline std::array<float, 16> box_matrix(std::array<float, 3> centre, std::array<float, 3> half, float angle_z = 0,
                                        float tilt_x = 0) {
  const double cz = std::cos(angle_z), sz = std::sin(angle_z), cx = std::cos(tilt_x), sx = std::sin(tilt_x);
  const double rz[3][3] = {{cz, -sz, 0}, {sz, cz, 0}, {0, 0, 1}};
  const double rx[3][3] = {{1, 0, 0}, {0, cx, -sx}, {0, sx, cx}};
  double r[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      r[i][j] = 0;
      for (int k = 0; k < 3; ++k) r[i][j] += rz[i][k] * rx[k][j];
    }
  std::array<float, 16> m{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m[i * 4 + j] = float(r[i][j] * half[j]);
    m[i * 4 + 3] = centre[i];
  }
  m[15] = 1;
  return m;
}

inline double triangle_area(const float* a, const float* b, const float* c) {
  const double u[3] = {double(b[0]) - a[0], double(b[1]) - a[1], double(b[2]) - a[2]};
  const double v[3] = {double(c[0]) - a[0], double(c[1]) - a[1], double(c[2]) - a[2]};
  const double x = u[1] * v[2] - u[2] * v[1], y = u[2] * v[0] - u[0] * v[2], z = u[0] * v[1] - u[1] * v[0];
  return 0.5 * std::sqrt(x * x + y * y + z * z);
}

inline double mesh_area(const float* positions, const int32_t* tris, std::size_t count) {
  double sum = 0;
  for (std::size_t t = 0; t < count; ++t)
    sum += triangle_area(positions + tris[t * 3] * 3, positions + tris[t * 3 + 1] * 3, positions + tris[t * 3 + 2] * 3);
  return sum;
}

}  // namespace fixtures

// Scenes and cameras for the renderer tests (a header included by test_render*.cpp).
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "strata/render.hpp"
#include "strata/shading.hpp"

namespace render_test {

struct TestMesh {
  std::vector<float> positions;
  std::vector<int32_t> triangles;
  std::vector<float> uvs;        // per corner (loop = 3 * tri + corner), optional
  std::vector<int32_t> materials;  // per triangle, optional

  strata::MeshView view() const {
    strata::MeshView v;
    v.positions = positions.data();
    v.vertex_count = positions.size() / 3;
    v.tri_vertices = triangles.data();
    v.triangle_count = triangles.size() / 3;
    if (!uvs.empty()) {
      v.loop_uvs = uvs.data();
      v.loop_count = uvs.size() / 2;
    }
    if (!materials.empty()) v.tri_materials = materials.data();
    return v;
  }
  int32_t add_vertex(float x, float y, float z) {
    positions.push_back(x);
    positions.push_back(y);
    positions.push_back(z);
    return static_cast<int32_t>(positions.size() / 3 - 1);
  }
  void add_triangle(int32_t a, int32_t b, int32_t c) { triangles.insert(triangles.end(), {a, b, c}); }
};

// an axis-aligned cube of half-size h about (cx, cy, cz), outward counter-clockwise, each face
// an n x n grid; `skip_front(i, j)` removes cells of the +z face (a hole)
template <class Skip>
TestMesh holed_cube(float h, int n, Skip skip_front, float cx = 0, float cy = 0, float cz = 0) {
  TestMesh m;
  struct Face {
    float n[3], u[3], v[3];
  };
  const Face faces[6] = {
      {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}},  {{-1, 0, 0}, {0, 0, 1}, {0, 1, 0}}, {{0, 1, 0}, {0, 0, 1}, {1, 0, 0}},
      {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}}, {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}},  {{0, 0, -1}, {0, 1, 0}, {1, 0, 0}},
  };
  for (int f = 0; f < 6; ++f) {
    const Face& F = faces[f];
    const int32_t base = static_cast<int32_t>(m.positions.size() / 3);
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        const float a = -1.0f + 2.0f * float(i) / float(n), b = -1.0f + 2.0f * float(j) / float(n);
        m.add_vertex(cx + h * (F.n[0] + a * F.u[0] + b * F.v[0]), cy + h * (F.n[1] + a * F.u[1] + b * F.v[1]),
                     cz + h * (F.n[2] + a * F.u[2] + b * F.v[2]));
      }
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        if (f == 4 && skip_front(i, j)) continue;
        const int32_t v00 = base + j * (n + 1) + i, v10 = v00 + 1, v01 = v00 + n + 1, v11 = v01 + 1;
        m.add_triangle(v00, v10, v11);
        m.add_triangle(v00, v11, v01);
      }
  }
  return m;
}
inline TestMesh cube(float h, int n = 1, float cx = 0, float cy = 0, float cz = 0) {
  return holed_cube(h, n, [](int, int) { return false; }, cx, cy, cz);
}

// a UV sphere, outward counter-clockwise
inline TestMesh sphere(float r, int rings, int segments, float cx = 0, float cy = 0, float cz = 0) {
  TestMesh m;
  const float pi = 3.14159265358979f;
  const int32_t top = m.add_vertex(cx, cy, cz + r);
  for (int i = 1; i < rings; ++i) {
    const float t = pi * float(i) / float(rings);
    for (int j = 0; j < segments; ++j) {
      const float p = 2 * pi * float(j) / float(segments);
      m.add_vertex(cx + r * std::sin(t) * std::cos(p), cy + r * std::sin(t) * std::sin(p), cz + r * std::cos(t));
    }
  }
  const int32_t bottom = m.add_vertex(cx, cy, cz - r);
  auto ring = [&](int i, int j) { return 1 + (i - 1) * segments + (j % segments); };
  for (int j = 0; j < segments; ++j) m.add_triangle(top, ring(1, j), ring(1, j + 1));
  for (int i = 1; i + 1 < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      m.add_triangle(ring(i, j), ring(i + 1, j), ring(i + 1, j + 1));
      m.add_triangle(ring(i, j), ring(i + 1, j + 1), ring(i, j + 1));
    }
  for (int j = 0; j < segments; ++j) m.add_triangle(ring(rings - 1, j), bottom, ring(rings - 1, j + 1));
  return m;
}

// row-major 4x4 matrices, OpenGL conventions (as mathutils gives them)
struct Mat4 {
  float m[16];
};

inline Mat4 perspective(float fovy, float aspect, float n, float f) {
  const float t = 1.0f / std::tan(fovy / 2);
  return {{t / aspect, 0, 0, 0, 0, t, 0, 0, 0, 0, (f + n) / (n - f), 2 * f * n / (n - f), 0, 0, -1, 0}};
}

inline Mat4 ortho(float l, float r, float b, float t, float n, float f) {
  return {{2 / (r - l), 0, 0, -(r + l) / (r - l), 0, 2 / (t - b), 0, -(t + b) / (t - b), 0, 0, -2 / (f - n),
           -(f + n) / (f - n), 0, 0, 0, 1}};
}

inline Mat4 look_at(strata::shading::Vec3 eye, strata::shading::Vec3 target, strata::shading::Vec3 up) {
  using namespace strata::shading;
  const Vec3 f = normalize(target - eye);
  const Vec3 s = normalize(cross(f, up));
  const Vec3 u = cross(s, f);
  return {{s.x, s.y, s.z, -dot(s, eye), u.x, u.y, u.z, -dot(u, eye), -f.x, -f.y, -f.z, dot(f, eye), 0, 0, 0, 1}};
}

inline void set_camera(strata::RenderSettings& s, const Mat4& view, const Mat4& projection) {
  for (int i = 0; i < 16; ++i) {
    s.view[i] = view.m[i];
    s.projection[i] = projection.m[i];
  }
}

// a flat-coloured material
inline strata::MaterialView flat(float r, float g, float b, float roughness = 0.5f, float metallic = 0.0f) {
  strata::MaterialView m;
  m.base_color_factor[0] = r;
  m.base_color_factor[1] = g;
  m.base_color_factor[2] = b;
  m.roughness_factor = roughness;
  m.metallic_factor = metallic;
  return m;
}

// the linear colour of a flat material seen face-on (normal = direction to the viewer)
inline strata::shading::Vec3 face_on(const strata::MaterialView& m) {
  strata::shading::Surface s;
  s.base_color = {m.base_color_factor[0], m.base_color_factor[1], m.base_color_factor[2]};
  s.roughness = m.roughness_factor;
  s.metallic = m.metallic_factor;
  s.normal = {0, 0, 1};
  return strata::shading::shade(s, {0, 0, 1});
}

inline const float* pixel(const strata::RenderResult& r, int x, int y) {
  return r.rgba.data() + (std::size_t(y) * r.width + x) * 4;
}

}  // namespace render_test

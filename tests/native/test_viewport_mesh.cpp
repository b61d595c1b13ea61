// The indexed vertex buffers behind the GPU layer view's batches (strata/viewport_mesh.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "strata/viewport_mesh.hpp"
#include "test_clip_fixtures.hpp"

namespace {

// two triangles of a unit square in z = 0 (counter-clockwise from +z), UVs = xy
const std::vector<float> square_positions = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
const std::vector<int32_t> square_triangles = {0, 1, 2, 0, 2, 3};
const std::vector<float> square_uvs = {0, 0, 1, 0, 1, 1, 0, 0, 1, 1, 0, 1};  // per corner (no tri_loops)

strata::MeshView square() {
  strata::MeshView v;
  v.positions = square_positions.data();
  v.vertex_count = 4;
  v.tri_vertices = square_triangles.data();
  v.triangle_count = 2;
  v.loop_count = 6;
  v.loop_uvs = square_uvs.data();
  return v;
}

// the attribute `values` (`n` floats per vertex) of triangle corner k, through the index buffer
std::vector<float> at_corner(const strata::ViewportMesh& m, const std::vector<float>& values, int n, std::size_t k) {
  const std::size_t v = m.indices.at(k);
  return std::vector<float>(values.begin() + long(v * n), values.begin() + long(v * n + n));
}

TEST(ViewportMesh, CornersWithEqualAttributesShareAVertex) {
  strata::ViewportMesh out;
  ASSERT_TRUE(strata::build_viewport_mesh(square(), false, out).ok());
  // the diagonal's two vertices have the same normal and UV in both triangles: 4 vertices, not 6
  ASSERT_EQ(out.vertex_count(), 4u);
  ASSERT_EQ(out.indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3}));  // numbered in first use
  for (std::size_t k = 0; k < 6; ++k) EXPECT_FLOAT_EQ(at_corner(out, out.normals, 3, k)[2], 1.0f) << k;
  EXPECT_EQ(at_corner(out, out.positions, 3, 4), (std::vector<float>{1, 1, 0}));  // triangle 1's corner 1: vertex 2
  EXPECT_TRUE(out.has_uvs);
  EXPECT_EQ(at_corner(out, out.uvs, 2, 5), (std::vector<float>{0, 1}));
  for (const float t : out.tangents) EXPECT_EQ(t, 0.0f);  // not asked for
}

TEST(ViewportMesh, AUvSeamOrANormalCreaseSplitsAVertex) {
  std::vector<float> seam = square_uvs;
  seam[3 * 2] = 0.5f;  // triangle 1's corner 0 (vertex 0) lies elsewhere in the UV map
  strata::MeshView v = square();
  v.loop_uvs = seam.data();
  strata::ViewportMesh out;
  ASSERT_TRUE(strata::build_viewport_mesh(v, false, out).ok());
  EXPECT_EQ(out.vertex_count(), 5u);
  EXPECT_EQ(at_corner(out, out.uvs, 2, 3), (std::vector<float>{0.5f, 0}));
  EXPECT_EQ(at_corner(out, out.uvs, 2, 0), (std::vector<float>{0, 0}));

  // a fold along the diagonal: the face normals differ, so neither diagonal vertex is shared
  std::vector<float> folded = square_positions;
  folded[3 * 3 + 2] = 0.5f;  // vertex 3 lifted
  v = square();
  v.positions = folded.data();
  ASSERT_TRUE(strata::build_viewport_mesh(v, false, out).ok());
  EXPECT_EQ(out.vertex_count(), 6u);
  const std::vector<float> n0 = at_corner(out, out.normals, 3, 0), n1 = at_corner(out, out.normals, 3, 3);
  EXPECT_FLOAT_EQ(n0[2], 1.0f);
  EXPECT_LT(n1[2], 0.95f);
}

TEST(ViewportMesh, TangentsFromTheUvsAreFlatPerTriangleLikeTheCpuRenderer) {
  strata::ViewportMesh out;
  ASSERT_TRUE(strata::build_viewport_mesh(square(), true, out).ok());
  // u grows along +x, v along +y: tangent +x, bitangent sign +1 on every corner
  for (std::size_t k = 0; k < 6; ++k) {
    const std::vector<float> t = at_corner(out, out.tangents, 4, k);
    EXPECT_GT(t[0], 0.0f) << k;
    EXPECT_FLOAT_EQ(t[1], 0.0f) << k;
    EXPECT_FLOAT_EQ(t[3], 1.0f) << k;
  }
  // mirrored UVs flip the sign
  std::vector<float> mirrored = square_uvs;
  for (std::size_t i = 0; i < mirrored.size(); i += 2) mirrored[i] = 1.0f - mirrored[i];
  strata::MeshView v = square();
  v.loop_uvs = mirrored.data();
  ASSERT_TRUE(strata::build_viewport_mesh(v, true, out).ok());
  for (std::size_t k = 0; k < 6; ++k) EXPECT_FLOAT_EQ(at_corner(out, out.tangents, 4, k)[3], -1.0f) << k;

  // a triangle's flat tangent is its own: UVs stretched in v over triangle 1 double its d position / d u,
  // so vertex 0, which has the same UV in both triangles, is shared only without tangents
  std::vector<float> stretched = square_uvs;
  stretched[4 * 2 + 1] = 2.0f;  // triangle 1's corners 1 and 2 (vertices 2 and 3): v = 2
  stretched[5 * 2 + 1] = 2.0f;
  v = square();
  v.loop_uvs = stretched.data();
  ASSERT_TRUE(strata::build_viewport_mesh(v, true, out).ok());
  EXPECT_EQ(out.vertex_count(), 6u);
  ASSERT_TRUE(strata::build_viewport_mesh(v, false, out).ok());
  EXPECT_EQ(out.vertex_count(), 5u);  // without tangents only vertex 2's two UVs differ
}

TEST(ViewportMesh, TrianglesAreGroupedByMaterialKeepingTheirOrder) {
  const std::vector<int32_t> triangles = {0, 1, 2, 0, 2, 3, 0, 1, 3};
  const std::vector<int32_t> materials = {1, 0, 1};
  strata::MeshView v = square();
  v.tri_vertices = triangles.data();
  v.triangle_count = 3;
  v.loop_uvs = nullptr;
  v.loop_count = 9;
  v.tri_materials = materials.data();
  v.material_count = 2;
  strata::ViewportMesh out;
  ASSERT_TRUE(strata::build_viewport_mesh(v, false, out).ok());
  ASSERT_EQ(out.material_first, (std::vector<uint32_t>{0, 1}));
  ASSERT_EQ(out.material_count, (std::vector<uint32_t>{1, 2}));
  // material 0: source triangle 1 (corner 1 = vertex 2); material 1: triangles 0 then 2
  EXPECT_EQ(at_corner(out, out.positions, 3, 1), (std::vector<float>{1, 1, 0}));
  EXPECT_EQ(at_corner(out, out.positions, 3, 3), (std::vector<float>{0, 0, 0}));  // triangle 0, corner 0 = vertex 0
  EXPECT_EQ(at_corner(out, out.positions, 3, 8), (std::vector<float>{0, 1, 0}));  // triangle 2, corner 2 = vertex 3
  EXPECT_FALSE(out.has_uvs);
}

TEST(ViewportMesh, ASmoothClosedMeshNeedsAboutOneVertexPerTwoTriangles) {
  // a UV sphere's rings, smooth (loop normals = vertex normals), UVs per vertex except the seam
  const int segments = 64, rings = 32;
  fixtures::Mesh sphere;
  for (int r = 0; r <= rings; ++r)
    for (int s = 0; s <= segments; ++s) {  // s = segments repeats s = 0's position: the seam
      const double theta = M_PI * r / rings, phi = 2 * M_PI * (s % segments) / segments;
      sphere.positions.insert(sphere.positions.end(), {float(std::sin(theta) * std::cos(phi)),
                                                       float(std::sin(theta) * std::sin(phi)), float(std::cos(theta))});
    }
  const auto id = [&](int r, int s) { return int32_t(r * (segments + 1) + s); };
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      for (const int32_t k : {id(r, s), id(r + 1, s), id(r + 1, s + 1), id(r, s), id(r + 1, s + 1), id(r, s + 1)}) {
        sphere.tris.push_back(k);
        sphere.normals.insert(sphere.normals.end(), sphere.positions.begin() + k * 3, sphere.positions.begin() + k * 3 + 3);
        sphere.uvs.insert(sphere.uvs.end(), {float(k % (segments + 1)) / segments, float(k / (segments + 1)) / rings});
      }
    }
  const strata::MeshView v = sphere.view();
  strata::ViewportMesh out;
  ASSERT_TRUE(strata::build_viewport_mesh(v, false, out).ok());
  EXPECT_EQ(out.vertex_count(), v.vertex_count);  // every (vertex, normal, UV) once
  EXPECT_LT(double(out.vertex_count()) / double(v.triangle_count), 0.53);
  for (std::size_t k = 0; k < out.indices.size(); ++k) {  // each corner draws its own attributes
    // (one material: the corners keep the mesh's order, corner k is loop k)
    ASSERT_EQ(std::memcmp(at_corner(out, out.normals, 3, k).data(), sphere.normals.data() + k * 3, 12), 0) << k;
    ASSERT_EQ(std::memcmp(at_corner(out, out.uvs, 2, k).data(), sphere.uvs.data() + k * 2, 8), 0) << k;
  }
}

TEST(ViewportMesh, RefusesAnIndexPastTheVertices) {
  const std::vector<int32_t> triangles = {0, 1, 9};
  strata::MeshView v = square();
  v.tri_vertices = triangles.data();
  v.triangle_count = 1;
  v.loop_uvs = nullptr;
  v.loop_count = 3;
  strata::ViewportMesh out;
  const strata::Status status = strata::build_viewport_mesh(v, false, out);
  EXPECT_FALSE(status.ok());
  EXPECT_TRUE(out.positions.empty());
}

}  // namespace

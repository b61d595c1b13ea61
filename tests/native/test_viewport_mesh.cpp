// The per-corner expansion behind the GPU layer view's vertex buffers (strata/viewport_mesh.hpp).
#include <gtest/gtest.h>

#include <vector>

#include "strata/viewport_mesh.hpp"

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

TEST(ViewportCorners, ThreeCornersPerTriangleWithFaceNormalsWhenTheMeshHasNone) {
  strata::CornerMesh out;
  ASSERT_TRUE(strata::expand_corners(square(), out).ok());
  ASSERT_EQ(out.positions.size(), 6u * 3);
  ASSERT_EQ(out.normals.size(), 6u * 3);
  for (int c = 0; c < 6; ++c) EXPECT_FLOAT_EQ(out.normals[c * 3 + 2], 1.0f);
  // corner 4 is triangle 1's second corner: vertex 2
  EXPECT_FLOAT_EQ(out.positions[4 * 3 + 0], 1.0f);
  EXPECT_FLOAT_EQ(out.positions[4 * 3 + 1], 1.0f);
  EXPECT_TRUE(out.has_uvs);
  EXPECT_FLOAT_EQ(out.uvs[5 * 2 + 1], 1.0f);
}

TEST(ViewportCorners, TangentsFromTheUvsAreFlatPerTriangleLikeTheCpuRenderer) {
  strata::CornerMesh out;
  ASSERT_TRUE(strata::expand_corners(square(), out).ok());
  // u grows along +x, v along +y: tangent +x, bitangent sign +1 on every corner
  for (int c = 0; c < 6; ++c) {
    EXPECT_GT(out.tangents[c * 4 + 0], 0.0f) << c;
    EXPECT_FLOAT_EQ(out.tangents[c * 4 + 1], 0.0f) << c;
    EXPECT_FLOAT_EQ(out.tangents[c * 4 + 3], 1.0f) << c;
  }
  // mirrored UVs flip the sign
  std::vector<float> mirrored = square_uvs;
  for (std::size_t i = 0; i < mirrored.size(); i += 2) mirrored[i] = 1.0f - mirrored[i];
  strata::MeshView v = square();
  v.loop_uvs = mirrored.data();
  ASSERT_TRUE(strata::expand_corners(v, out).ok());
  for (int c = 0; c < 6; ++c) EXPECT_FLOAT_EQ(out.tangents[c * 4 + 3], -1.0f) << c;
}

TEST(ViewportCorners, TrianglesAreGroupedByMaterialKeepingTheirOrder) {
  const std::vector<int32_t> triangles = {0, 1, 2, 0, 2, 3, 0, 1, 3};
  const std::vector<int32_t> materials = {1, 0, 1};
  strata::MeshView v = square();
  v.tri_vertices = triangles.data();
  v.triangle_count = 3;
  v.loop_uvs = nullptr;
  v.loop_count = 9;
  v.tri_materials = materials.data();
  v.material_count = 2;
  strata::CornerMesh out;
  ASSERT_TRUE(strata::expand_corners(v, out).ok());
  ASSERT_EQ(out.material_first, (std::vector<uint32_t>{0, 1}));
  ASSERT_EQ(out.material_count, (std::vector<uint32_t>{1, 2}));
  // material 0: source triangle 1 (corner 1 = vertex 2); material 1: triangles 0 then 2
  EXPECT_FLOAT_EQ(out.positions[1 * 3 + 1], 1.0f);
  EXPECT_FLOAT_EQ(out.positions[3 * 3 + 0], 0.0f);   // triangle 0, corner 0 = vertex 0
  EXPECT_FLOAT_EQ(out.positions[8 * 3 + 1], 1.0f);   // triangle 2, corner 2 = vertex 3
  EXPECT_FALSE(out.has_uvs);
}

TEST(ViewportCorners, RefusesAnIndexPastTheVertices) {
  const std::vector<int32_t> triangles = {0, 1, 9};
  strata::MeshView v = square();
  v.tri_vertices = triangles.data();
  v.triangle_count = 1;
  v.loop_uvs = nullptr;
  v.loop_count = 3;
  strata::CornerMesh out;
  const strata::Status status = strata::expand_corners(v, out);
  EXPECT_FALSE(status.ok());
  EXPECT_TRUE(out.positions.empty());
}

}  // namespace

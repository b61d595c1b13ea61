#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "strata/mesh.hpp"

namespace {

// a unit tetrahedron, outward oriented
const std::vector<float> tet_positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
const std::vector<int32_t> tet_triangles = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};

strata::MeshView view_of(const std::vector<float>& p, const std::vector<int32_t>& t) {
  strata::MeshView v;
  v.positions = p.data();
  v.vertex_count = p.size() / 3;
  v.tri_vertices = t.data();
  v.triangle_count = t.size() / 3;
  return v;
}

TEST(MeshCheck, MeasuresCountsAndBoundingBoxOfATetrahedron) {
  strata::MeshCheck check;
  ASSERT_TRUE(strata::check_mesh(view_of(tet_positions, tet_triangles), check).ok());
  EXPECT_EQ(check.vertex_count, 4u);
  EXPECT_EQ(check.triangle_count, 4u);
  EXPECT_EQ(check.degenerate_triangles, 0u);
  EXPECT_EQ(check.non_finite_values, 0u);
  EXPECT_EQ(check.bbox_min, (std::array<float, 3>{0, 0, 0}));
  EXPECT_EQ(check.bbox_max, (std::array<float, 3>{1, 1, 1}));
}

TEST(MeshCheck, CountsZeroAreaAndRepeatedVertexTrianglesAsDegenerate) {
  std::vector<float> p = {0, 0, 0, 1, 0, 0, 2, 0, 0, 0, 1, 0};
  std::vector<int32_t> t = {0, 1, 2,   // collinear
                            0, 0, 3,   // repeated vertex
                            0, 1, 3};  // fine
  strata::MeshCheck check;
  ASSERT_TRUE(strata::check_mesh(view_of(p, t), check).ok());
  EXPECT_EQ(check.degenerate_triangles, 2u);
}

TEST(MeshCheck, CountsNonFiniteValuesAndKeepsThemOutOfTheBoundingBox) {
  std::vector<float> p = tet_positions;
  p.push_back(std::numeric_limits<float>::quiet_NaN());
  p.push_back(5);
  p.push_back(std::numeric_limits<float>::infinity());
  std::vector<int32_t> t = tet_triangles;
  t.insert(t.end(), {0, 1, 4});
  strata::MeshCheck check;
  ASSERT_TRUE(strata::check_mesh(view_of(p, t), check).ok());
  EXPECT_EQ(check.non_finite_values, 2u);
  EXPECT_EQ(check.degenerate_triangles, 1u);
  EXPECT_EQ(check.bbox_max[2], 1.0f);
}

TEST(MeshCheck, RefusesAVertexIndexOutOfRangeAndNamesTheTriangle) {
  std::vector<int32_t> t = {0, 1, 2, 0, 1, 4};
  strata::MeshCheck check;
  const strata::Status s = strata::check_mesh(view_of(tet_positions, t), check);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("triangle 1 uses vertex 4"), std::string::npos) << s.message();
}

TEST(MeshCheck, RefusesNegativeIndicesAndLoopIndicesOutOfRange) {
  std::vector<int32_t> t = {0, -1, 2};
  strata::MeshCheck check;
  EXPECT_FALSE(strata::check_mesh(view_of(tet_positions, t), check).ok());

  std::vector<int32_t> loops = {0, 1, 7};
  std::vector<float> uvs(6 * 2, 0.0f);
  strata::MeshView v = view_of(tet_positions, {0, 1, 2});
  std::vector<int32_t> tri = {0, 1, 2};
  v.tri_vertices = tri.data();
  v.tri_loops = loops.data();
  v.loop_uvs = uvs.data();
  v.loop_count = 6;
  const strata::Status s = strata::check_mesh(v, check);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("corner (loop) 7"), std::string::npos) << s.message();
}

TEST(MeshCheck, AcceptsLoopIndicesWithoutPerCornerData) {
  // an STL layer: Blender's loop indices come along, but there are no UVs or normals to index
  strata::MeshView v = view_of(tet_positions, tet_triangles);
  std::vector<int32_t> loops(12);
  for (int i = 0; i < 12; ++i) loops[i] = i;
  v.tri_loops = loops.data();
  strata::MeshCheck check;
  EXPECT_TRUE(strata::check_mesh(v, check).ok());
}

TEST(MeshCheck, RefusesMaterialIndicesBeyondTheMaterialCount) {
  strata::MeshView v = view_of(tet_positions, tet_triangles);
  std::vector<int32_t> materials = {0, 1, 2, 1};
  v.tri_materials = materials.data();
  v.material_count = 2;
  strata::MeshCheck check;
  const strata::Status s = strata::check_mesh(v, check);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("material index 2"), std::string::npos) << s.message();
}

TEST(MeshCheck, AcceptsAnEmptyMesh) {
  strata::MeshView v;
  strata::MeshCheck check;
  ASSERT_TRUE(strata::check_mesh(v, check).ok());
  EXPECT_EQ(check.triangle_count, 0u);
}

}  // namespace

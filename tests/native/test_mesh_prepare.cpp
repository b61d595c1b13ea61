#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "strata/mesh_prepare.hpp"

namespace {

// a unit square quad in z = 0 facing +z, plus a concave L-shaped hexagon next to it
struct Fixture {
  std::vector<float> positions = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0,                    // quad 0..3
                                  2, 0, 0, 4, 0, 0, 4, 1, 0, 3, 1, 0, 3, 3, 0, 2, 3, 0};  // L 4..9
  std::vector<int32_t> loops = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
  std::vector<int32_t> starts = {0, 4};
  std::vector<int32_t> totals = {4, 6};
  strata::PolygonMeshView view() const {
    strata::PolygonMeshView v;
    v.positions = positions.data();
    v.vertex_count = positions.size() / 3;
    v.loop_vertices = loops.data();
    v.loop_count = loops.size();
    v.face_loop_starts = starts.data();
    v.face_loop_totals = totals.data();
    v.face_count = starts.size();
    return v;
  }
};

double signed_area_z(const strata::PreparedMesh& m, std::size_t t) {
  const float* a = &m.positions[3 * m.tri_vertices[3 * t]];
  const float* b = &m.positions[3 * m.tri_vertices[3 * t + 1]];
  const float* c = &m.positions[3 * m.tri_vertices[3 * t + 2]];
  return 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
}

TEST(MeshPrepare, SplitsQuadsLikeBlendersLoopTriangles) {
  Fixture f;
  strata::PreparedMesh out;
  ASSERT_TRUE(strata::prepare_mesh(f.view(), true, out).ok());
  ASSERT_GE(out.tri_vertices.size(), 6u);
  EXPECT_EQ(std::vector<int32_t>(out.tri_loops.begin(), out.tri_loops.begin() + 6),
            (std::vector<int32_t>{0, 1, 2, 0, 2, 3}));
}

TEST(MeshPrepare, EarClipsAConcaveNgonIntoCounterClockwiseTrianglesCoveringItsArea) {
  Fixture f;
  strata::PreparedMesh out;
  ASSERT_TRUE(strata::prepare_mesh(f.view(), false, out).ok());
  ASSERT_EQ(out.tri_vertices.size() / 3, 2u + 4u);
  double area = 0;
  for (std::size_t t = 2; t < 6; ++t) {
    EXPECT_GT(signed_area_z(out, t), 0.0) << "triangle " << t;
    area += signed_area_z(out, t);
  }
  EXPECT_NEAR(area, 2.0 * 1.0 + 1.0 * 2.0, 1e-9);  // the L: 2x1 foot plus 1x2 upright
}

TEST(MeshPrepare, AMirroringMatrixKeepsTrianglesCounterClockwiseFromOutsideAndNormalsOutward) {
  Fixture f;
  const float mirror_x[16] = {-1, 0, 0, 5, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  strata::PolygonMeshView v = f.view();
  v.matrix = mirror_x;
  strata::PreparedMesh out;
  ASSERT_TRUE(strata::prepare_mesh(v, true, out).ok());
  EXPECT_FLOAT_EQ(out.positions[3], 4.0f);  // vertex 1 (1,0,0) -> (4,0,0)
  for (std::size_t t = 0; t < out.tri_vertices.size() / 3; ++t) EXPECT_GT(signed_area_z(out, t), 0.0);
  for (std::size_t l = 0; l < f.loops.size(); ++l) EXPECT_NEAR(out.loop_normals[3 * l + 2], 1.0f, 1e-6);
}

TEST(MeshPrepare, FlatFacesUseTheFaceNormalAndSmoothFacesTheAngleWeightedVertexNormal) {
  // two faces of a roof meeting at the ridge x = 1: left slope up, right slope down
  std::vector<float> p = {0, 0, 0, 1, 0, 1, 1, 1, 1, 0, 1, 0, 2, 0, 0, 2, 1, 0};
  std::vector<int32_t> loops = {0, 1, 2, 3, 1, 4, 5, 2};
  std::vector<int32_t> starts = {0, 4}, totals = {4, 4};
  std::vector<uint8_t> smooth = {1, 0};
  strata::PolygonMeshView v;
  v.positions = p.data();
  v.vertex_count = 6;
  v.loop_vertices = loops.data();
  v.loop_count = loops.size();
  v.face_loop_starts = starts.data();
  v.face_loop_totals = totals.data();
  v.face_count = 2;
  v.face_smooth = smooth.data();
  strata::PreparedMesh out;
  ASSERT_TRUE(strata::prepare_mesh(v, true, out).ok());
  // smooth face 0 at the ridge vertex 1 (loop 1): average of both slopes = straight up
  EXPECT_NEAR(out.loop_normals[3 * 1 + 0], 0.0f, 1e-6);
  EXPECT_NEAR(out.loop_normals[3 * 1 + 2], 1.0f, 1e-6);
  // flat face 1 (loop 4, same vertex): its own slope, leaning +x
  EXPECT_NEAR(out.loop_normals[3 * 4 + 0], std::sqrt(0.5f), 1e-6);
  EXPECT_NEAR(out.loop_normals[3 * 4 + 2], std::sqrt(0.5f), 1e-6);
}

TEST(MeshPrepare, RefusesFacesWhoseLoopsRunPastTheLoopArray) {
  Fixture f;
  f.totals[1] = 7;
  strata::PreparedMesh out;
  const strata::Status s = strata::prepare_mesh(f.view(), true, out);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("face 1"), std::string::npos) << s.message();
}

TEST(MeshPrepare, RefusesANonFiniteWorldMatrix) {
  Fixture f;
  float bad[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  bad[3] = std::nanf("");
  strata::PolygonMeshView v = f.view();
  v.matrix = bad;
  strata::PreparedMesh out;
  EXPECT_FALSE(strata::prepare_mesh(v, true, out).ok());
}

}  // namespace

// Baking RTI normals and albedo into a layer's UV space: by UVs, and by projection from a camera
// (facing, occlusion and the tangent frame of a rotated layer).
#include <gtest/gtest.h>

#include "strata/rti.hpp"
#include "test_rti_fixtures.hpp"

namespace {

using namespace rti_test;

// a flat quad in the z = height plane over [-1, 1]^2 (rotated by `turns` quarter turns about z),
// UVs over [0, 1]^2, normal +z (or -z when flipped)
struct Quad {
  std::vector<float> positions, uvs;
  std::vector<int32_t> tris;
  strata::MeshView view() const {
    strata::MeshView v;
    v.positions = positions.data();
    v.vertex_count = positions.size() / 3;
    v.tri_vertices = tris.data();
    v.triangle_count = tris.size() / 3;
    v.loop_uvs = uvs.data();
    v.loop_count = tris.size();
    return v;
  }
};

Quad quad(double height, int turns = 0, bool flipped = false, double half = 1.0) {
  Quad q;
  const double corners[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  const double c = std::cos(turns * pi / 2), s = std::sin(turns * pi / 2);
  for (const auto& k : corners) {
    const double x = k[0] * half, y = k[1] * half;
    q.positions.insert(q.positions.end(), {float(c * x - s * y), float(s * x + c * y), float(height)});
  }
  std::vector<int32_t> tris = flipped ? std::vector<int32_t>{0, 2, 1, 0, 3, 2} : std::vector<int32_t>{0, 1, 2, 0, 2, 3};
  q.tris = tris;
  for (int32_t v : tris) {
    q.uvs.push_back(float((corners[v][0] + 1) / 2));
    q.uvs.push_back(float((corners[v][1] + 1) / 2));
  }
  return q;
}

// a camera at z = 5 looking down -z, orthographic over [-1, 1]^2 (row-major, Blender's rows)
strata::RtiBakeOptions top_camera(int size) {
  strata::RtiBakeOptions o;
  o.mapping = strata::RtiMapping::projection;
  o.width = o.height = size;
  o.dilate = 0;
  o.view = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, -5, 0, 0, 0, 1};
  o.projection = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, -0.2f, -1, 0, 0, 0, 1};
  return o;
}

std::array<double, 3> decode(const std::vector<float>& rgba, std::size_t texel) {
  return {2.0 * rgba[texel * 4] - 1.0, 2.0 * rgba[texel * 4 + 1] - 1.0, 2.0 * rgba[texel * 4 + 2] - 1.0};
}

TEST(RtiBake, UvMappingCopiesRtiNormalsAndAlbedoIntoTextureSpace) {
  const Surface s = make_surface(32, 32);
  const strata::Rti rti = exact_ptm(s, strata::RtiColor::lrgb);
  const Quad q = quad(0.0);
  strata::RtiBakeOptions o;
  o.width = o.height = 32;
  strata::RtiBakeResult r;
  ASSERT_TRUE(strata::rti_bake(rti, q.view(), o, r).ok());
  EXPECT_EQ(r.texels_covered, 32u * 32u);
  for (std::size_t i = 0; i < 32 * 32; ++i) {
    const auto n = decode(r.normal_rgba, i);
    EXPECT_LT(angle_degrees({float(n[0]), float(n[1]), float(n[2])}, s.normal[i]), 1.0) << i;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(r.albedo_rgba[i * 4 + c], s.albedo[i][c], 1e-4);
    EXPECT_EQ(r.albedo_rgba[i * 4 + 3], 1.0f);
  }
}

TEST(RtiBake, ProjectionFromAnAlignedCameraMatchesTheUvBake) {
  const Surface s = make_surface(32, 32);
  const strata::Rti rti = exact_ptm(s, strata::RtiColor::rgb);
  const Quad q = quad(0.0);
  strata::RtiBakeResult by_uv, by_camera;
  strata::RtiBakeOptions o;
  o.width = o.height = 32;
  o.dilate = 0;
  ASSERT_TRUE(strata::rti_bake(rti, q.view(), o, by_uv).ok());
  const strata::Status st = strata::rti_bake(rti, q.view(), top_camera(32), by_camera);
  ASSERT_TRUE(st.ok()) << st.message();
  EXPECT_EQ(by_camera.texels_covered, 32u * 32u);
  for (std::size_t i = 0; i < by_uv.normal_rgba.size(); ++i) EXPECT_NEAR(by_camera.normal_rgba[i], by_uv.normal_rgba[i], 1e-4);
  for (std::size_t i = 0; i < by_uv.albedo_rgba.size(); ++i) EXPECT_NEAR(by_camera.albedo_rgba[i], by_uv.albedo_rgba[i], 1e-4);
}

TEST(RtiBake, ProjectionOntoARotatedLayerExpressesNormalsInItsTangentFrame) {
  // the layer turned a quarter turn about z: its tangent (along U) now points along world +y
  const Surface s = make_surface(24, 24);
  const strata::Rti rti = exact_ptm(s, strata::RtiColor::lrgb);
  const Quad q = quad(0.0, 1);
  strata::RtiBakeResult r;
  ASSERT_TRUE(strata::rti_bake(rti, q.view(), top_camera(24), r).ok());
  EXPECT_EQ(r.texels_covered, 24u * 24u);
  // texel (x, y) is at world (-(2y'-1), 2x'-1): the RTI pixel there is (W-1-y, x)
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 24; ++x) {
      const auto& n = s.normal[static_cast<std::size_t>(x) * 24 + (23 - y)];
      // world normal n; tangent T = +y, bitangent B = -x, normal +z
      const std::array<double, 3> expected{n[1], -n[0], n[2]};
      const auto got = decode(r.normal_rgba, static_cast<std::size_t>(y) * 24 + x);
      EXPECT_LT(angle_degrees({float(got[0]), float(got[1]), float(got[2])}, expected), 1.0) << x << "," << y;
    }
}

TEST(RtiBake, HiddenAndBackFacingTexelsStayEmpty) {
  const Surface s = make_surface(32, 32);
  const strata::Rti rti = exact_ptm(s, strata::RtiColor::lrgb);
  // the layer: a quad at z = 0 and, nearer the camera, a small one at z = 1 over the centre (its own
  // UVs overlap the first's, so both bake into the same texture; the hidden centre stays empty)
  Quad lower = quad(0.0), upper = quad(1.0, 0, false, 0.5);
  Quad both = lower;
  const int32_t base = int32_t(lower.positions.size() / 3);
  both.positions.insert(both.positions.end(), upper.positions.begin(), upper.positions.end());
  for (int32_t v : upper.tris) both.tris.push_back(v + base);
  // the upper quad's UVs squeezed into the top-right corner of the texture
  for (std::size_t i = 0; i < upper.uvs.size(); ++i) both.uvs.push_back(0.875f + upper.uvs[i] * 0.125f);
  strata::RtiBakeResult r;
  ASSERT_TRUE(strata::rti_bake(rti, both.view(), top_camera(32), r).ok());
  // texel at the lower quad's centre: hidden by the upper quad
  const std::size_t centre = 16 * 32 + 16;
  EXPECT_EQ(r.albedo_rgba[centre * 4 + 3], 0.0f);
  EXPECT_EQ(r.normal_rgba[centre * 4 + 2], 1.0f);  // flat normal left there
  const std::size_t corner = 2 * 32 + 2;
  EXPECT_EQ(r.albedo_rgba[corner * 4 + 3], 1.0f);
  EXPECT_LT(r.texels_covered, r.texels_in_uv);

  strata::RtiBakeResult back;
  ASSERT_TRUE(strata::rti_bake(rti, quad(0.0, 0, true).view(), top_camera(32), back).ok());
  EXPECT_EQ(back.texels_covered, 0u);
  EXPECT_EQ(back.texels_in_uv, 32u * 32u);
}

TEST(RtiBake, MeshWithoutUvsIsRefused) {
  const Surface s = make_surface(8, 8);
  Quad q = quad(0.0);
  strata::MeshView v = q.view();
  v.loop_uvs = nullptr;
  strata::RtiBakeResult r;
  const strata::Status st = strata::rti_bake(exact_ptm(s, strata::RtiColor::lrgb), v, {}, r);
  EXPECT_NE(st.message().find("no UV map"), std::string::npos) << st.message();
}

}  // namespace

// RTI relighting in the renderer: coefficient maps baked into UV space, evaluated per fragment
// (rti_shade_fragment), equal to relighting the RTI image directly, for every mode.
#include <gtest/gtest.h>

#include <cmath>

#include "render/rti_shade.hpp"
#include "strata/render.hpp"
#include "strata/rti.hpp"
#include "test_render_scenes.hpp"
#include "test_rti_fixtures.hpp"

namespace {

using namespace rti_test;

// a flat quad over [-1, 1]^2 at z = 0, UVs over [0, 1]^2, facing +z
render_test::TestMesh make_quad() {
  render_test::TestMesh m;
  const float corner_uv[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  for (const auto& uv : corner_uv) m.add_vertex(2 * uv[0] - 1, 2 * uv[1] - 1, 0);
  m.add_triangle(0, 1, 2);
  m.add_triangle(0, 2, 3);
  for (int32_t v : m.triangles) m.uvs.insert(m.uvs.end(), {corner_uv[v][0], corner_uv[v][1]});
  return m;
}
using Quad = render_test::TestMesh;

struct Baked {
  strata::RtiBakeResult result;
  strata::RtiView view(const strata::Rti& rti, const strata::RelightParams& params) const {
    strata::RtiView v;
    v.width = result.width;
    v.height = result.height;
    v.plane_count = result.coefficient_planes;
    const std::size_t plane = std::size_t(result.width) * result.height * 4;
    for (int p = 0; p < v.plane_count; ++p) v.planes[p] = result.coefficient_rgba.data() + p * plane;
    v.setup = strata::rti_relight_setup(rti.basis, rti.color, rti.terms, params);
    return v;
  }
};

Baked bake_uv(const strata::Rti& rti, const Quad& q) {
  strata::RtiBakeOptions o;
  o.width = rti.width;
  o.height = rti.height;
  o.coefficients = true;
  Baked b;
  EXPECT_TRUE(strata::rti_bake(rti, q.view(), o, b.result).ok());
  return b;
}

// the fragment's colour as the renderer writes it (sRGB), or -1 when the RTI gave none
std::array<float, 3> shade_srgb(const strata::RtiView& view, float u, float v,
                                strata::ShadingMode mode = strata::ShadingMode::pbr) {
  const float uv[2] = {u, v};
  strata::shading::Vec3 c;
  if (!strata::rti_shade_fragment(view, mode, uv, c)) return {-1, -1, -1};
  return {strata::shading::linear_to_srgb(c.x), strata::shading::linear_to_srgb(c.y),
          strata::shading::linear_to_srgb(c.z)};
}

strata::RelightParams params_for(strata::RelightMode mode, std::array<float, 3> light) {
  strata::RelightParams p;
  p.mode = mode;
  p.light = light;
  return p;
}

const strata::RelightMode all_modes[] = {strata::RelightMode::standard, strata::RelightMode::specular_enhancement,
                                         strata::RelightMode::diffuse_gain, strata::RelightMode::normals};

// the largest difference between the fragments at texel centres and rti_relight's image
double worst_against_relight(const strata::Rti& rti, const Baked& baked, const strata::RelightParams& params) {
  std::vector<float> expected;
  EXPECT_TRUE(strata::rti_relight(rti, params, expected).ok());
  const strata::RtiView view = baked.view(rti, params);
  double worst = 0;
  for (int y = 0; y < rti.height; ++y)
    for (int x = 0; x < rti.width; ++x) {
      const auto got = shade_srgb(view, (x + 0.5f) / rti.width, (y + 0.5f) / rti.height);
      const std::size_t i = std::size_t(y) * rti.width + x;
      for (int c = 0; c < 3; ++c) worst = std::max(worst, std::fabs(double(got[c]) - expected[i * 4 + c]));
    }
  return worst;
}

TEST(RtiShade, FragmentsAtTexelCentresEqualRelightingTheRtiInEveryMode) {
  const Surface s = make_surface(24, 20);
  const Quad q = make_quad();
  for (const strata::Rti& rti : {exact_ptm(s, strata::RtiColor::lrgb), exact_ptm(s, strata::RtiColor::rgb),
                                 fit_rti(s, strata::RtiBasis::hsh, strata::RtiColor::rgb, 9),
                                 fit_rti(s, strata::RtiBasis::ptm, strata::RtiColor::lum, 6)}) {
    const Baked baked = bake_uv(rti, q);
    ASSERT_EQ(baked.result.coefficient_planes, strata::rti_coefficient_planes(rti.color, rti.terms));
    for (strata::RelightMode mode : all_modes)
      EXPECT_LE(worst_against_relight(rti, baked, params_for(mode, {-0.5f, 0.3f, 0.8f})), 1.0 / 255.0)
          << rti.terms << " terms, mode " << int(mode);
  }
}

TEST(RtiShade, LightFromTheLeftBrightensLeftFacingSlopes) {
  const Surface s = make_surface(32, 32);
  const strata::Rti rti = fit_rti(s, strata::RtiBasis::hsh, strata::RtiColor::lum, 9);
  const Baked baked = bake_uv(rti, make_quad());
  auto mean_by_slope = [&](std::array<float, 3> light, bool left) {
    const strata::RtiView view = baked.view(rti, params_for(strata::RelightMode::standard, light));
    double sum = 0;
    int count = 0;
    for (int y = 0; y < 32; ++y)
      for (int x = 0; x < 32; ++x) {
        const double nx = s.normal[std::size_t(y) * 32 + x][0];
        if (left ? nx > -0.15 : nx < 0.15) continue;
        sum += shade_srgb(view, (x + 0.5f) / 32, (y + 0.5f) / 32)[0];
        ++count;
      }
    return sum / count;
  };
  const std::array<float, 3> from_left{-0.8f, 0.0f, 0.6f}, from_right{0.8f, 0.0f, 0.6f};
  EXPECT_GT(mean_by_slope(from_left, true), mean_by_slope(from_left, false) + 0.05);
  EXPECT_GT(mean_by_slope(from_right, false), mean_by_slope(from_right, true) + 0.05);
}

TEST(RtiShade, GeometryShadingAndTexelsTheRtiDidNotSeeShadeNormally) {
  const Surface s = make_surface(16, 16);
  const strata::Rti rti = exact_ptm(s, strata::RtiColor::lrgb);
  // a camera that sees only the left half of the quad (orthographic over x in [-2, 0])
  strata::RtiBakeOptions o;
  o.mapping = strata::RtiMapping::projection;
  o.width = o.height = 16;
  o.dilate = 0;
  o.coefficients = true;
  o.view = {1, 0, 0, 1, 0, 1, 0, 0, 0, 0, 1, -5, 0, 0, 0, 1};
  o.projection = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, -0.2f, -1, 0, 0, 0, 1};
  Baked baked;
  ASSERT_TRUE(strata::rti_bake(rti, make_quad().view(), o, baked.result).ok());
  const strata::RtiView view = baked.view(rti, strata::RelightParams{});
  EXPECT_GE(shade_srgb(view, 0.2f, 0.5f)[0], 0.0f);  // seen
  EXPECT_LT(shade_srgb(view, 0.8f, 0.5f)[0], 0.0f);  // outside the RTI's frame: not relit
  EXPECT_LT(shade_srgb(view, 0.2f, 0.5f, strata::ShadingMode::geometry)[0], 0.0f);
  EXPECT_LT(shade_srgb(strata::RtiView{}, 0.2f, 0.5f)[0], 0.0f);
}

TEST(RtiShade, BadViewsAreRefusedNamingTheLayer) {
  const Surface s = make_surface(8, 8);
  const strata::Rti rti = exact_ptm(s, strata::RtiColor::lrgb);
  const Baked baked = bake_uv(rti, make_quad());
  const strata::RtiView good = baked.view(rti, strata::RelightParams{});
  EXPECT_TRUE(strata::check_rti_view(good, "layers[0]").ok());
  EXPECT_TRUE(strata::check_rti_view(strata::RtiView{}, "layers[0]").ok());  // no RTI
  strata::RtiView v = good;
  v.plane_count = 2;
  EXPECT_NE(strata::check_rti_view(v, "layers[1]").message().find("layers[1] rti"), std::string::npos);
  v = good;
  v.planes[1] = nullptr;
  EXPECT_FALSE(strata::check_rti_view(v, "layers[0]").ok());
  v = good;
  v.setup.params.light[0] = NAN;
  EXPECT_FALSE(strata::check_rti_view(v, "layers[0]").ok());
  v = good;
  v.setup.params.light = {1, 0, 0};  // changed without new weights
  EXPECT_NE(strata::check_rti_view(v, "layers[0]").message().find("weights"), std::string::npos);
  v = good;
  v.width = 0;
  EXPECT_FALSE(strata::check_rti_view(v, "layers[0]").ok());
  v = good;
  v.setup.terms = 9;
  EXPECT_FALSE(strata::check_rti_view(v, "layers[0]").ok());
}

TEST(RtiShade, CoefficientMapsAreRefusedWhenTheyWouldNotFitInMemory) {
  const Surface s = make_surface(4, 4);
  const strata::Rti rti = fit_rti(s, strata::RtiBasis::hsh, strata::RtiColor::rgb, 9);
  strata::RtiBakeOptions o;
  o.width = o.height = 16384;
  o.coefficients = true;
  strata::RtiBakeResult r;
  const strata::Status status = strata::rti_bake(rti, make_quad().view(), o, r);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("GiB"), std::string::npos);
}

// the renderer: a quad filling an orthographic view, one pixel per texel, one layer
strata::RenderResult render_quad(const Quad& q, const strata::RtiView& rti, int width, int height,
                                 strata::ShadingMode shading = strata::ShadingMode::pbr) {
  std::vector<strata::LayerView> layers(1);
  layers[0].mesh = q.view();
  layers[0].rti = rti;
  strata::RenderSettings settings;
  const float view[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, -5, 0, 0, 0, 1};
  const float projection[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, -0.2f, -1, 0, 0, 0, 1};
  std::copy(view, view + 16, settings.view);
  std::copy(projection, projection + 16, settings.projection);
  settings.width = width;
  settings.height = height;
  settings.shading = shading;
  strata::RenderResult out;
  EXPECT_TRUE(strata::render(layers, settings, out).ok());
  return out;
}

TEST(RtiShade, RenderedQuadEqualsRelightingTheRtiAtEachPixelInEveryMode) {
  const Surface s = make_surface(32, 24);
  const Quad q = make_quad();
  for (const strata::Rti& rti : {exact_ptm(s, strata::RtiColor::lrgb),
                                 fit_rti(s, strata::RtiBasis::hsh, strata::RtiColor::rgb, 9)}) {
    const Baked baked = bake_uv(rti, q);
    for (strata::RelightMode mode : all_modes) {
      const strata::RelightParams params = params_for(mode, {0.4f, -0.3f, 0.85f});
      std::vector<float> expected;
      ASSERT_TRUE(strata::rti_relight(rti, params, expected).ok());
      const strata::RenderResult image = render_quad(q, baked.view(rti, params), rti.width, rti.height);
      double worst = 0;
      for (std::size_t i = 0; i < rti.pixel_count(); ++i) {
        EXPECT_EQ(image.rgba[i * 4 + 3], 1.0f);
        for (int c = 0; c < 3; ++c) worst = std::max(worst, std::fabs(double(image.rgba[i * 4 + c]) - expected[i * 4 + c]));
      }
      EXPECT_LE(worst, 1.0 / 255.0) << rti.terms << " terms, mode " << int(mode);
    }
  }
}

TEST(RtiShade, RenderedQuadLitFromTheLeftIsBrighterOnLeftFacingSlopes) {
  const Surface s = make_surface(32, 32);
  const strata::Rti rti = exact_ptm(s, strata::RtiColor::lum);
  const Quad q = make_quad();
  const Baked baked = bake_uv(rti, q);
  const auto left = render_quad(q, baked.view(rti, params_for(strata::RelightMode::standard, {-0.8f, 0, 0.6f})), 32, 32);
  const auto right = render_quad(q, baked.view(rti, params_for(strata::RelightMode::standard, {0.8f, 0, 0.6f})), 32, 32);
  double left_facing = 0, right_facing = 0;
  for (std::size_t i = 0; i < 32 * 32; ++i) {
    const double d = double(left.rgba[i * 4]) - right.rgba[i * 4];
    if (s.normal[i][0] < -0.15) left_facing += d;
    if (s.normal[i][0] > 0.15) right_facing += d;
  }
  EXPECT_GT(left_facing, 0.0);
  EXPECT_LT(right_facing, 0.0);
  // geometry shading ignores the RTI: both lights give the same image
  const auto g1 = render_quad(q, baked.view(rti, params_for(strata::RelightMode::standard, {-0.8f, 0, 0.6f})), 32, 32,
                              strata::ShadingMode::geometry);
  const auto g2 = render_quad(q, baked.view(rti, params_for(strata::RelightMode::standard, {0.8f, 0, 0.6f})), 32, 32,
                              strata::ShadingMode::geometry);
  EXPECT_EQ(g1.rgba, g2.rgba);
}

}  // namespace

// The section in the layer view (docs/section.md): the layers sawn off on the plane's removed
// side, and each layer's band capped in the tint of the innermost layer that contains the cut.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "strata/render.hpp"
#include "test_render_scenes.hpp"

namespace {

using namespace render_test;
using strata::shading::Vec3;

constexpr int size = 128;
constexpr float half_extent = 1.25f;  // the orthographic view shows [-1.25, 1.25] square
constexpr float pixel_size = 2.0f * half_extent / size;

// nested spheres of radii 1.0, 0.8 and 0.6 about the origin, tinted red, green and blue
struct NestedSpheres {
  TestMesh meshes[3] = {sphere(1.0f, 64, 128), sphere(0.8f, 64, 128), sphere(0.6f, 64, 128)};
  Vec3 tints[3] = {{0.9f, 0.1f, 0.1f}, {0.1f, 0.8f, 0.2f}, {0.2f, 0.3f, 0.9f}};
  std::vector<strata::LayerView> layers(float tint_strength = 1.0f) const {
    std::vector<strata::LayerView> out(3);
    for (int i = 0; i < 3; ++i) {
      out[i].mesh = meshes[i].view();
      out[i].materials = {flat(0.5f, 0.5f, 0.5f)};
      out[i].has_tint = true;
      out[i].tint[0] = tints[i].x, out[i].tint[1] = tints[i].y, out[i].tint[2] = tints[i].z;
      out[i].tint_strength = tint_strength;
      out[i].name = "sphere " + std::to_string(i);
    }
    return out;
  }
};

// an orthographic camera on the +z axis (eye_z > 0) or the -z axis looking at the origin
strata::RenderSettings settings(float eye_z, strata::RenderPath path = strata::RenderPath::per_layer) {
  strata::RenderSettings s;
  set_camera(s, look_at({0, 0, eye_z}, {0, 0, 0}, {0, 1, 0}),
             ortho(-half_extent, half_extent, -half_extent, half_extent, 0.1f, 20.0f));
  s.width = s.height = size;
  s.shading = strata::ShadingMode::geometry;
  s.path = path;
  return s;
}

// the plane z = 0, its +z half removed
void cut_at_z0(strata::RenderSettings& s) {
  s.has_section = true;
  s.section[0] = 0, s.section[1] = 0, s.section[2] = 2.0f, s.section[3] = 0;  // (need not be unit length)
}

strata::RenderResult render_ok(const std::vector<strata::LayerView>& layers, const strata::RenderSettings& s) {
  strata::RenderResult r;
  const strata::Status status = strata::render(layers, s, r);
  EXPECT_TRUE(status.ok()) << status.message();
  return r;
}

float distance_from_centre(int x, int y) {
  const float px = -half_extent + (float(x) + 0.5f) * pixel_size, py = -half_extent + (float(y) + 0.5f) * pixel_size;
  return std::sqrt(px * px + py * py);
}

// which of the three caps' colours (or none, -1) the pixel shows, within 1/255
int ring_of(const strata::RenderResult& r, int x, int y, const Vec3 caps[3]) {
  const float* p = pixel(r, x, y);
  if (p[3] == 0.0f) return -1;
  for (int i = 0; i < 3; ++i) {
    const Vec3 c = caps[i];
    if (std::fabs(p[0] - strata::shading::linear_to_srgb(c.x)) < 1.0f / 255 &&
        std::fabs(p[1] - strata::shading::linear_to_srgb(c.y)) < 1.0f / 255 &&
        std::fabs(p[2] - strata::shading::linear_to_srgb(c.z)) < 1.0f / 255)
      return i;
  }
  return -2;  // some other colour
}

void expect_rings(const strata::RenderResult& r, const NestedSpheres& scene) {
  // seen along the plane's normal: the flat cap faces the viewer
  const Vec3 light = strata::shading::diffuse_lighting({0, 0, 1}, {0, 0, 1}, 1.0f);
  const Vec3 caps[3] = {scene.tints[0] * light, scene.tints[1] * light, scene.tints[2] * light};
  const float radii[3] = {1.0f, 0.8f, 0.6f};
  int checked = 0;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const float d = distance_from_centre(x, y);
      bool near_edge = false;
      for (float radius : radii) near_edge = near_edge || std::fabs(d - radius) <= pixel_size;
      if (near_edge) continue;  // within one pixel of a ring's edge: either colour
      const int expected = d > 1.0f ? -1 : d > 0.8f ? 0 : d > 0.6f ? 1 : 2;
      ASSERT_EQ(ring_of(r, x, y, caps), expected) << "pixel " << x << ", " << y << " at radius " << d;
      ++checked;
    }
  EXPECT_GT(checked, size * size * 3 / 4);
}

TEST(RenderSection, NestedSpheresCutThroughTheCentreShowConcentricRingsInTheThreeTints) {
  NestedSpheres scene;
  for (strata::RenderPath path : {strata::RenderPath::per_layer, strata::RenderPath::abuffer}) {
    strata::RenderSettings s = settings(5.0f, path);
    cut_at_z0(s);
    expect_rings(render_ok(scene.layers(), s), scene);
  }
}

TEST(RenderSection, TheCapsTintDoesNotDependOnTheTintStrengthOrTheHighlight) {
  NestedSpheres scene;
  std::vector<strata::LayerView> layers = scene.layers(0.0f);
  layers[0].highlight = true;
  strata::RenderSettings s = settings(5.0f);
  s.v_alpha = 0.9f;
  cut_at_z0(s);
  expect_rings(render_ok(layers, s), scene);
}

TEST(RenderSection, BothPathsGiveTheSameImageAndDiagnostics) {
  NestedSpheres scene;
  // an oblique plane, a perspective camera off the axis: caps of varying depth and lighting
  strata::RenderSettings s[2];
  for (int i = 0; i < 2; ++i) {
    set_camera(s[i], look_at({2.0f, 1.5f, 3.0f}, {0, 0, 0}, {0, 0, 1}), perspective(0.8f, 1.0f, 0.1f, 20.0f));
    s[i].width = s[i].height = 96;
    s[i].has_section = true;
    s[i].section[0] = 0.3f, s[i].section[1] = 0.5f, s[i].section[2] = 0.8f, s[i].section[3] = -0.1f;
    s[i].diagnostics = true;
  }
  s[1].path = strata::RenderPath::abuffer;
  const strata::RenderResult a = render_ok(scene.layers(0.5f), s[0]), b = render_ok(scene.layers(0.5f), s[1]);
  EXPECT_EQ(a.rgba, b.rgba);
  EXPECT_EQ(a.fragment_count, b.fragment_count);
  EXPECT_EQ(a.front_layer, b.front_layer);
  EXPECT_EQ(a.layer_depth, b.layer_depth);
  // and the per-layer image without diagnostics (back faces skipped) is the same too
  s[0].diagnostics = false;
  EXPECT_EQ(render_ok(scene.layers(0.5f), s[0]).rgba, a.rgba);
}

TEST(RenderSection, SeenFromTheKeptSideTheSurfacesHideTheCapsAsWithoutASection) {
  NestedSpheres scene;
  strata::RenderSettings cut = settings(-5.0f), whole = settings(-5.0f);
  cut_at_z0(cut);
  const strata::RenderResult a = render_ok(scene.layers(0.5f), cut), b = render_ok(scene.layers(0.5f), whole);
  EXPECT_EQ(a.rgba, b.rgba);
}

TEST(RenderSection, APlaneThatMissesTheLayersChangesNothingAndOneBeyondThemRemovesAll) {
  NestedSpheres scene;
  strata::RenderSettings missing = settings(5.0f), whole = settings(5.0f), all = settings(5.0f);
  missing.has_section = all.has_section = true;
  missing.section[3] = -1.5f;  // z > 1.5 removed: nothing there
  all.section[3] = 1.5f;       // z > -1.5 removed: everything
  EXPECT_EQ(render_ok(scene.layers(), missing).rgba, render_ok(scene.layers(), whole).rgba);
  const strata::RenderResult none = render_ok(scene.layers(), all);
  for (std::size_t i = 0; i < none.rgba.size(); ++i) ASSERT_EQ(none.rgba[i], 0.0f);
}

TEST(RenderSection, AlphaBlendingShowsTheClippedShellsWithoutCaps) {
  NestedSpheres scene;
  strata::RenderSettings s = settings(5.0f);
  s.mode = strata::ViewMode::alpha_blend;
  s.diagnostics = true;
  const strata::RenderResult whole = render_ok(scene.layers(), s);
  cut_at_z0(s);
  const strata::RenderResult cut = render_ok(scene.layers(), s);
  const std::size_t centre = std::size_t(size / 2) * size + size / 2;
  EXPECT_EQ(whole.fragment_count[centre], 6u);  // both sheets of three spheres
  EXPECT_EQ(cut.fragment_count[centre], 3u);    // the lower sheets only
  // three back faces blended: less coverage than six fragments, and no flat cap colour
  EXPECT_LT(cut.rgba[centre * 4 + 3], whole.rgba[centre * 4 + 3]);
  EXPECT_GT(cut.rgba[centre * 4 + 3], 0.0f);
}

TEST(RenderSection, AZeroOrNonFinitePlaneIsRefusedWithTheArgumentNamed) {
  NestedSpheres scene;
  strata::RenderSettings s = settings(5.0f);
  s.has_section = true;
  s.section[2] = 0.0f;
  strata::RenderResult r;
  strata::Status status = strata::render(scene.layers(), s, r);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("section"), std::string::npos) << status.message();
  EXPECT_TRUE(r.rgba.empty());
  s.section[2] = 1.0f;
  s.section[3] = std::numeric_limits<float>::quiet_NaN();
  status = strata::render(scene.layers(), s, r);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("section"), std::string::npos) << status.message();
}

}  // namespace

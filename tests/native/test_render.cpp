// The layer view's selection and weights on scenes with known colours (ARCHITECTURE.md §4).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "strata/render.hpp"
#include "test_render_scenes.hpp"

namespace {

using namespace render_test;
using strata::shading::Vec3;

constexpr int size = 64;

// three nested cubes (half-sizes 1, 0.7, 0.4) seen face-on by an orthographic camera on +z
struct NestedCubes {
  TestMesh meshes[3] = {cube(1.0f, 2), cube(0.7f, 2), cube(0.4f, 2)};
  strata::MaterialView materials[3] = {flat(0.9f, 0.1f, 0.1f), flat(0.1f, 0.8f, 0.2f, 0.3f),
                                       flat(0.2f, 0.3f, 0.9f, 0.8f, 0.5f)};
  std::vector<strata::LayerView> layers(std::initializer_list<int> highlighted = {}) const {
    std::vector<strata::LayerView> out(3);
    for (int i = 0; i < 3; ++i) {
      out[i].mesh = meshes[i].view();
      out[i].materials = {materials[i]};
      out[i].name = "cube " + std::to_string(i);
    }
    for (int h : highlighted) out[std::size_t(h)].highlight = true;
    return out;
  }
};

strata::RenderSettings ortho_settings(float v_alpha = 0.5f, strata::RenderPath path = strata::RenderPath::per_layer) {
  strata::RenderSettings s;
  set_camera(s, look_at({0, 0, 5}, {0, 0, 0}, {0, 1, 0}), ortho(-1.25f, 1.25f, -1.25f, 1.25f, 0.1f, 20.0f));
  s.width = s.height = size;
  s.shading = strata::ShadingMode::geometry;
  s.v_alpha = v_alpha;
  s.path = path;
  return s;
}

strata::RenderResult render_ok(const std::vector<strata::LayerView>& layers, const strata::RenderSettings& s) {
  strata::RenderResult r;
  const strata::Status status = strata::render(layers, s, r);
  EXPECT_TRUE(status.ok()) << status.message();
  return r;
}

void expect_pixel(const strata::RenderResult& r, int x, int y, Vec3 linear, float alpha, float tolerance = 2e-5f) {
  const float* p = pixel(r, x, y);
  EXPECT_NEAR(p[3], alpha, 1e-6f) << "pixel " << x << ", " << y;
  if (alpha == 0) {
    EXPECT_EQ(p[0], 0.0f);
    EXPECT_EQ(p[1], 0.0f);
    EXPECT_EQ(p[2], 0.0f);
    return;
  }
  EXPECT_NEAR(p[0], strata::shading::linear_to_srgb(linear.x), tolerance) << "pixel " << x << ", " << y;
  EXPECT_NEAR(p[1], strata::shading::linear_to_srgb(linear.y), tolerance) << "pixel " << x << ", " << y;
  EXPECT_NEAR(p[2], strata::shading::linear_to_srgb(linear.z), tolerance) << "pixel " << x << ", " << y;
}

Vec3 weighted(std::initializer_list<std::pair<float, Vec3>> parts) {
  Vec3 sum;
  float w = 0;
  for (const auto& p : parts) {
    sum = sum + p.second * p.first;
    w += p.first;
  }
  return sum * (1.0f / w);
}

// pixel (32, 32) sees all three cubes; pixel (7, 32) only the outer one
constexpr int centre = size / 2;
constexpr int outer_only = 7;  // x = -1.25 + 7.5 * 2.5 / 64 = -0.96: inside cube 0, outside cube 1

TEST(RenderWeights, NestedCubesWithNothingHighlightedAverageTheThreeColoursEqually) {
  NestedCubes scene;
  for (float v : {0.0f, 0.5f, 1.0f}) {
    const strata::RenderResult r = render_ok(scene.layers(), ortho_settings(v));
    const Vec3 c0 = face_on(scene.materials[0]), c1 = face_on(scene.materials[1]), c2 = face_on(scene.materials[2]);
    expect_pixel(r, centre, centre, weighted({{1, c0}, {1, c1}, {1, c2}}), 1);
    expect_pixel(r, outer_only, centre, c0, 1);
    expect_pixel(r, 0, 0, {}, 0);  // outside every cube: transparent
  }
}

TEST(RenderWeights, OneHighlightedLayerGetsVAlphaAndTheOthersShareTheRest) {
  NestedCubes scene;
  const Vec3 c0 = face_on(scene.materials[0]), c1 = face_on(scene.materials[1]), c2 = face_on(scene.materials[2]);
  // d = 1 (the middle cube), k = 3: alpha = v for it, (1 - v) / 2 for the others
  {
    const strata::RenderResult r = render_ok(scene.layers({1}), ortho_settings(0.5f));
    expect_pixel(r, centre, centre, weighted({{0.25f, c0}, {0.5f, c1}, {0.25f, c2}}), 1);
    expect_pixel(r, outer_only, centre, c0, 1);  // only cube 0 present: renormalized to its colour
  }
  {
    const strata::RenderResult r = render_ok(scene.layers({1}), ortho_settings(0.0f));
    expect_pixel(r, centre, centre, weighted({{0.5f, c0}, {0.5f, c2}}), 1);
  }
  {
    const strata::RenderResult r = render_ok(scene.layers({1}), ortho_settings(1.0f));
    expect_pixel(r, centre, centre, c1, 1);
    expect_pixel(r, outer_only, centre, {}, 0);  // v = 1 and the highlighted layer absent: uncovered
  }
}

TEST(RenderWeights, TwoHighlightedLayersShareVAlphaAndAllHighlightedIsEqualWeights) {
  NestedCubes scene;
  const Vec3 c0 = face_on(scene.materials[0]), c1 = face_on(scene.materials[1]), c2 = face_on(scene.materials[2]);
  const strata::RenderResult r = render_ok(scene.layers({0, 2}), ortho_settings(0.8f));
  expect_pixel(r, centre, centre, weighted({{0.4f, c0}, {0.2f, c1}, {0.4f, c2}}), 1);
  const strata::RenderResult all = render_ok(scene.layers({0, 1, 2}), ortho_settings(0.9f));
  expect_pixel(all, centre, centre, weighted({{1, c0}, {1, c1}, {1, c2}}), 1);
}

TEST(RenderWeights, WeightsOfThePresentLayersSumToOne) {
  for (std::size_t k : {1u, 2u, 3u, 5u, 16u})
    for (std::size_t d = 0; d <= k; ++d)
      for (float v : {0.0f, 0.3f, 0.5f, 1.0f}) {
        float sum = 0;
        for (std::size_t l = 0; l < k; ++l) sum += strata::layer_weight(l < d, d, k, v);
        EXPECT_NEAR(sum, 1.0f, 1e-6f) << "k " << k << " d " << d << " v " << v;
      }
  EXPECT_FLOAT_EQ(strata::layer_weight(true, 1, 3, 0.5f), 0.5f);
  EXPECT_FLOAT_EQ(strata::layer_weight(false, 1, 3, 0.5f), 0.25f);
  EXPECT_FLOAT_EQ(strata::layer_weight(false, 0, 4, 0.9f), 0.25f);
}

TEST(RenderSelection, LookingThroughAHoleAtTheLayersOwnBackFaceLeavesItAbsent) {
  NestedCubes scene;
  // cube 0 with the centre cell of its 3 x 3 front face cut out
  const TestMesh holed = holed_cube(1.0f, 3, [](int i, int j) { return i == 1 && j == 1; });
  std::vector<strata::LayerView> layers = scene.layers();
  layers[0].mesh = holed.view();
  for (strata::RenderPath path : {strata::RenderPath::per_layer, strata::RenderPath::abuffer}) {
    strata::RenderSettings s = ortho_settings(0.5f, path);
    s.diagnostics = true;
    const strata::RenderResult r = render_ok(layers, s);
    const Vec3 c0 = face_on(scene.materials[0]), c1 = face_on(scene.materials[1]), c2 = face_on(scene.materials[2]);
    // the hole spans x, y in (-1/3, 1/3): cube 0 is absent there, the inner cubes show alone
    expect_pixel(r, centre, centre, weighted({{1, c1}, {1, c2}}), 1);
    EXPECT_EQ(r.front_layer[centre * size + centre], 1);
    // outside the hole cube 0 is present again
    const int beside = 18;  // x = -0.52: in cube 1, outside the hole and the inner cube
    expect_pixel(r, beside, centre, weighted({{1, c0}, {1, c1}}), 1);
    // no silhouette artefacts: every covered pixel is one of the expected composites
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        const int front = r.front_layer[std::size_t(y) * size + x];
        EXPECT_TRUE(front == -1 || front == 0 || front == 1) << x << ", " << y;
      }
  }
}

TEST(RenderSelection, AFoldOfTwoFrontFacesCountsOnlyTheNearestOne) {
  // layer 0: two parallel front-facing quads (a fold), near red and far blue; layer 1 behind
  TestMesh fold;
  for (float z : {0.5f, 0.2f}) {
    const int32_t a = fold.add_vertex(-1, -1, z), b = fold.add_vertex(1, -1, z), c = fold.add_vertex(1, 1, z),
                  d = fold.add_vertex(-1, 1, z);
    fold.add_triangle(a, b, c);
    fold.add_triangle(a, c, d);
  }
  fold.materials = {0, 0, 1, 1};
  const TestMesh back = cube(0.5f, 1, 0, 0, -1);
  std::vector<strata::LayerView> layers(2);
  layers[0].mesh = fold.view();
  layers[0].materials = {flat(1, 0, 0), flat(0, 0, 1)};
  layers[1].mesh = back.view();
  layers[1].materials = {flat(0, 1, 0)};
  for (strata::RenderPath path : {strata::RenderPath::per_layer, strata::RenderPath::abuffer}) {
    const strata::RenderResult r = render_ok(layers, ortho_settings(0.5f, path));
    expect_pixel(r, centre, centre, weighted({{1, face_on(flat(1, 0, 0))}, {1, face_on(flat(0, 1, 0))}}), 1);
    expect_pixel(r, outer_only, centre, face_on(flat(1, 0, 0)), 1);  // only the fold's near sheet
  }
}

TEST(RenderSelection, CoplanarSurfacesOfTwoLayersAreBothPresent) {
  TestMesh a = cube(0.8f, 1), b = cube(0.8f, 1);  // the same surface twice
  std::vector<strata::LayerView> layers(2);
  layers[0].mesh = a.view();
  layers[0].materials = {flat(1, 0, 0)};
  layers[1].mesh = b.view();
  layers[1].materials = {flat(0, 0, 1)};
  for (strata::RenderPath path : {strata::RenderPath::per_layer, strata::RenderPath::abuffer}) {
    const strata::RenderResult r = render_ok(layers, ortho_settings(0.5f, path));
    expect_pixel(r, centre, centre, weighted({{1, face_on(flat(1, 0, 0))}, {1, face_on(flat(0, 0, 1))}}), 1);
  }
}

TEST(RenderClipping, AGroundPlaneReachingBehindTheCameraDrawsBelowTheHorizonOnly) {
  TestMesh ground;  // y = -1, from 10 behind the camera to 100 in front
  const int32_t a = ground.add_vertex(-100, -1, 10), b = ground.add_vertex(100, -1, 10),
                c = ground.add_vertex(100, -1, -100), d = ground.add_vertex(-100, -1, -100);
  ground.add_triangle(a, b, c);
  ground.add_triangle(a, c, d);
  TestMesh behind;  // entirely behind the camera
  behind.add_triangle(behind.add_vertex(-1, -1, 3), behind.add_vertex(1, -1, 3), behind.add_vertex(0, 1, 3));
  std::vector<strata::LayerView> layers(2);
  layers[0].mesh = ground.view();
  layers[0].materials = {flat(0.5f, 0.5f, 0.5f)};
  layers[1].mesh = behind.view();
  for (strata::RenderPath path : {strata::RenderPath::per_layer, strata::RenderPath::abuffer}) {
    strata::RenderSettings s;
    set_camera(s, look_at({0, 0, 0}, {0, 0, -1}, {0, 1, 0}), perspective(1.2f, 1.0f, 0.1f, 1000.0f));
    s.width = s.height = size;
    s.path = path;
    s.diagnostics = true;
    const strata::RenderResult r = render_ok(layers, s);
    std::size_t above = 0, below = 0;
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        const bool covered = pixel(r, x, y)[3] > 0;
        if (y >= size / 2) above += covered;
        if (y < size / 2 - 1) below += covered;
        EXPECT_NE(r.front_layer[std::size_t(y) * size + x], 1);  // the triangle behind is never drawn
      }
    EXPECT_EQ(above, 0u);  // no wrap-around from the vertices behind the camera
    EXPECT_EQ(below, std::size_t(size) * (size / 2 - 1));
  }
}

TEST(RenderClipping, DegenerateAndZeroAreaTrianglesAddNoFragments) {
  NestedCubes scene;
  TestMesh with_junk = scene.meshes[0];
  const int32_t a = with_junk.add_vertex(-2, 0, 2), b = with_junk.add_vertex(0, 0, 2), c = with_junk.add_vertex(2, 0, 2);
  with_junk.add_triangle(a, b, c);  // collinear
  with_junk.add_triangle(a, a, b);  // repeated vertex
  with_junk.add_triangle(b, b, b);  // a point
  std::vector<strata::LayerView> clean = scene.layers(), junk = scene.layers();
  junk[0].mesh = with_junk.view();
  strata::RenderSettings s = ortho_settings();
  s.diagnostics = true;
  const strata::RenderResult r0 = render_ok(clean, s), r1 = render_ok(junk, s);
  EXPECT_EQ(r0.rgba, r1.rgba);
  EXPECT_EQ(r0.fragment_count, r1.fragment_count);
}

TEST(RenderInput, NaNVertexIsRefusedBeforeRenderingWithTheLayerNamed) {
  NestedCubes scene;
  TestMesh bad = scene.meshes[1];
  bad.positions[7] = std::numeric_limits<float>::quiet_NaN();
  std::vector<strata::LayerView> layers = scene.layers();
  layers[1].mesh = bad.view();
  strata::RenderResult r;
  const strata::Status s = strata::render(layers, ortho_settings(), r);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), strata::StatusCode::invalid_input);
  EXPECT_NE(s.message().find("layers[1] ('cube 1'): vertex 2"), std::string::npos) << s.message();
  EXPECT_TRUE(r.rgba.empty());
}

TEST(RenderInput, ARenderIntoAUsedResultEqualsOneIntoAFreshResultAndAFailureLeavesItEmpty) {
  // render() keeps the result's pixel buffer without clearing it: nothing of the previous image
  // may show, whatever the paths, modes and sizes, and a refused render leaves nothing behind
  NestedCubes scene;
  strata::RenderSettings full = ortho_settings();
  strata::RenderResult reused;
  ASSERT_TRUE(strata::render(scene.layers(), full, reused).ok());
  std::vector<strata::LayerView> one_layer = scene.layers();
  one_layer.resize(1);  // a smaller image of fewer layers: other colours, uncovered pixels
  for (strata::RenderPath path : {strata::RenderPath::per_layer, strata::RenderPath::abuffer})
    for (strata::ViewMode mode : {strata::ViewMode::layers, strata::ViewMode::alpha_blend})
      for (int side : {full.width, full.width / 2 + 3}) {
        strata::RenderSettings s = full;
        s.path = path;
        s.mode = mode;
        s.width = side;
        s.height = side - 1;
        const strata::RenderResult fresh = render_ok(one_layer, s);
        ASSERT_TRUE(strata::render(one_layer, s, reused).ok());
        EXPECT_EQ(reused.rgba, fresh.rgba) << side;
        ASSERT_TRUE(strata::render(scene.layers(), full, reused).ok());  // fill it with the other image again
      }
  strata::RenderSettings bad = full;
  bad.v_alpha = 2.0f;
  EXPECT_FALSE(strata::render(scene.layers(), bad, reused).ok());
  EXPECT_TRUE(reused.rgba.empty());
  EXPECT_EQ(reused.width, 0);
}

TEST(RenderInput, BadSettingsAreRefusedWithTheArgumentNamed) {
  NestedCubes scene;
  strata::RenderResult r;
  strata::RenderSettings s = ortho_settings();
  s.v_alpha = 1.5f;
  EXPECT_NE(strata::render(scene.layers(), s, r).message().find("v_alpha"), std::string::npos);
  s = ortho_settings();
  s.projection[5] = std::numeric_limits<float>::infinity();
  EXPECT_NE(strata::render(scene.layers(), s, r).message().find("projection_matrix"), std::string::npos);
  s = ortho_settings();
  s.width = 0;
  EXPECT_FALSE(strata::render(scene.layers(), s, r).ok());
  std::vector<strata::LayerView> many(65, scene.layers()[0]);
  EXPECT_NE(strata::render(many, ortho_settings(), r).message().find("at most 64"), std::string::npos);
  std::vector<strata::LayerView> layers = scene.layers();
  layers[2].materials[0].roughness_factor = std::numeric_limits<float>::quiet_NaN();
  EXPECT_NE(strata::render(layers, ortho_settings(), r).message().find("layers[2] ('cube 2') materials[0]"),
            std::string::npos);
}

TEST(RenderSelection, AnEmptyLayerIsNeverPresentButCountsInK) {
  NestedCubes scene;
  TestMesh empty;
  std::vector<strata::LayerView> layers(2);
  layers[0].mesh = empty.view();
  layers[1].mesh = scene.meshes[0].view();
  layers[1].materials = {scene.materials[0]};
  const strata::RenderResult r = render_ok(layers, ortho_settings());
  expect_pixel(r, centre, centre, face_on(scene.materials[0]), 1);
  layers[0].highlight = true;  // highlighted but empty, v = 1: nothing left to show
  const strata::RenderResult none = render_ok(layers, ortho_settings(1.0f));
  expect_pixel(none, centre, centre, {}, 0);
}

TEST(RenderSelection, OneLayerShowsItsOwnColourAndSixteenNestedLayersAverageAll) {
  NestedCubes scene;
  std::vector<strata::LayerView> one(1);
  one[0].mesh = scene.meshes[0].view();
  one[0].materials = {scene.materials[0]};
  expect_pixel(render_ok(one, ortho_settings()), centre, centre, face_on(scene.materials[0]), 1);

  std::vector<TestMesh> meshes;
  std::vector<strata::LayerView> layers(16);
  Vec3 expected;
  for (int i = 0; i < 16; ++i) meshes.push_back(cube(1.0f - 0.05f * float(i), 1));
  for (int i = 0; i < 16; ++i) {
    layers[std::size_t(i)].mesh = meshes[std::size_t(i)].view();
    layers[std::size_t(i)].materials = {flat(float(i) / 15.0f, 1.0f - float(i) / 15.0f, 0.5f)};
    expected = expected + face_on(layers[std::size_t(i)].materials[0]) * (1.0f / 16.0f);
  }
  for (strata::RenderPath path : {strata::RenderPath::per_layer, strata::RenderPath::abuffer}) {
    strata::RenderSettings s = ortho_settings(0.5f, path);
    s.diagnostics = true;
    const strata::RenderResult r = render_ok(layers, s);
    expect_pixel(r, centre, centre, expected, 1);
    EXPECT_EQ(r.fragment_count[centre * size + centre], 32u);
  }
}

TEST(RenderDiagnostics, NestedCubesReportSixFragmentsTheOuterLayerInFrontAndOrderedDepths) {
  NestedCubes scene;
  for (strata::RenderPath path : {strata::RenderPath::per_layer, strata::RenderPath::abuffer}) {
    strata::RenderSettings s = ortho_settings(0.5f, path);
    s.diagnostics = true;
    const strata::RenderResult r = render_ok(scene.layers(), s);
    const std::size_t p = centre * size + centre, pixels = size * size;
    EXPECT_EQ(r.fragment_count[p], 6u);
    EXPECT_EQ(r.front_layer[p], 0);
    EXPECT_LT(r.layer_depth[p], r.layer_depth[pixels + p]);
    EXPECT_LT(r.layer_depth[pixels + p], r.layer_depth[2 * pixels + p]);
    EXPECT_EQ(r.front_layer[0], -1);
    EXPECT_EQ(r.layer_depth[0], 1.0f);
    EXPECT_EQ(r.fragment_count[0], 0u);
  }
}

TEST(RenderTint, FullStrengthTintIsTintTimesLighting) {
  NestedCubes scene;
  std::vector<strata::LayerView> layers(1);
  layers[0].mesh = scene.meshes[0].view();
  layers[0].materials = {scene.materials[0]};
  layers[0].has_tint = true;
  layers[0].tint[0] = 0.2f, layers[0].tint[1] = 0.4f, layers[0].tint[2] = 1.0f;
  const strata::RenderResult r = render_ok(layers, ortho_settings());
  const Vec3 light = strata::shading::diffuse_lighting({0, 0, 1}, {0, 0, 1}, 1.0f);
  expect_pixel(r, centre, centre, Vec3{0.2f, 0.4f, 1.0f} * light, 1);
}

TEST(RenderAlphaBlend, LaterLayersAreBlendedOverEarlierOnesWhateverTheirDepth) {
  // the paper's Figure 3 problem: the inner layer, submitted later, lands on top
  TestMesh outer = cube(1.0f, 1), inner = cube(0.5f, 1);
  std::vector<strata::LayerView> layers(2);
  layers[0].mesh = outer.view();
  layers[0].materials = {flat(1, 0, 0)};
  layers[1].mesh = inner.view();
  layers[1].materials = {flat(0, 0, 1)};
  strata::RenderSettings s = ortho_settings();
  s.mode = strata::ViewMode::alpha_blend;
  const strata::RenderResult r = render_ok(layers, s);
  // every fragment with alpha 1/2 in order: outer front, outer back (submitted in triangle
  // order), then inner front and back; back faces are shaded with the normal flipped to us
  const Vec3 c0 = face_on(flat(1, 0, 0)), c1 = face_on(flat(0, 0, 1));
  const float* p = pixel(r, centre, centre);
  EXPECT_NEAR(p[3], 1.0f - 1.0f / 16.0f, 1e-6f);
  const float* q = pixel(r, outer_only, centre);  // only the outer cube: two fragments
  EXPECT_NEAR(q[3], 0.75f, 1e-6f);
  EXPECT_NEAR(q[0], strata::shading::linear_to_srgb(c0.x), 2e-5f);
  // the inner colour dominates the centre although it is behind
  EXPECT_GT(p[2], p[0]);
  (void)c1;
}

TEST(RenderProgress, ACancelledProgressStopsTheRender) {
  NestedCubes scene;
  strata::Progress progress;
  progress.cancel = true;
  strata::RenderResult r;
  EXPECT_EQ(strata::render(scene.layers(), ortho_settings(), r, &progress).code(), strata::StatusCode::cancelled);
}

TEST(RenderThreads, TheImageDoesNotDependOnTheThreadCount) {
  NestedCubes scene;
  strata::RenderSettings s;
  set_camera(s, look_at({2, 1.5f, 4}, {0, 0, 0}, {0, 0, 1}), perspective(0.9f, 1.0f, 0.1f, 50.0f));
  s.width = s.height = 150;
  s.diagnostics = true;
  s.threads = 1;
  const strata::RenderResult one = render_ok(scene.layers({1}), s);
  s.threads = 3;
  const strata::RenderResult three = render_ok(scene.layers({1}), s);
  EXPECT_EQ(one.rgba, three.rgba);
  EXPECT_EQ(one.front_layer, three.front_layer);
}

}  // namespace

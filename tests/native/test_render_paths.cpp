// The two render paths (per-layer nearest fragments, full A-buffer) agree on every pixel.
#include <gtest/gtest.h>

#include <random>

#include "strata/render.hpp"
#include "test_render_scenes.hpp"

namespace {

using namespace render_test;

// a random scene: nested and intersecting spheres, holed cubes and loose triangles of both
// facings, some of them around or behind the camera
struct RandomScene {
  std::vector<TestMesh> meshes;
  std::vector<strata::LayerView> layers;
  strata::RenderSettings settings;

  explicit RandomScene(unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-1, 1);
    const int k = 1 + int(rng() % 6);
    for (int l = 0; l < k; ++l) {
      TestMesh m;
      switch (rng() % 3) {
        case 0: m = sphere(1.2f - 0.15f * float(l) + 0.1f * u(rng), 8 + int(rng() % 8), 8 + int(rng() % 12), 0.2f * u(rng), 0.2f * u(rng), 0.2f * u(rng)); break;
        case 1: {
          const int hole = int(rng() % 3);
          m = holed_cube(1.0f - 0.1f * float(l), 3, [hole](int i, int j) { return i == hole && j == 1; }, 0.2f * u(rng),
                   0.2f * u(rng), 0.2f * u(rng));
          break;
        }
        default:
          for (int t = 0; t < 40; ++t) {
            const float cx = 1.5f * u(rng), cy = 1.5f * u(rng), cz = 1.5f * u(rng);
            const float size = rng() % 4 == 0 ? 0.05f : 0.5f;  // small ones too: a few pixels
            const int32_t a = m.add_vertex(cx + size * u(rng), cy + size * u(rng), cz + size * u(rng));
            const int32_t b = m.add_vertex(cx + size * u(rng), cy + size * u(rng), cz + size * u(rng));
            const int32_t c = m.add_vertex(cx + size * u(rng), cy + size * u(rng), cz + size * u(rng));
            m.add_triangle(a, b, c);
            // a copy on the same corners: the same depths (a tie the submission order breaks), or
            // reversed, which faces the other way with depths equal up to rounding
            if (rng() % 4 == 0) m.add_triangle(a, b, c);
            if (rng() % 4 == 0) m.add_triangle(c, b, a);
          }
      }
      meshes.push_back(std::move(m));
    }
    layers.resize(std::size_t(k));
    for (int l = 0; l < k; ++l) {
      layers[std::size_t(l)].mesh = meshes[std::size_t(l)].view();
      layers[std::size_t(l)].materials = {flat(0.5f + 0.5f * u(rng), 0.5f + 0.5f * u(rng), 0.5f + 0.5f * u(rng))};
      layers[std::size_t(l)].highlight = rng() % 3 == 0;
    }
    const float distance = (rng() % 4 == 0) ? 0.8f : 3.0f + 2.0f * u(rng);  // sometimes inside the scene
    const strata::shading::Vec3 eye = strata::shading::normalize({u(rng), u(rng), u(rng)}) * distance;
    set_camera(settings, look_at(eye, {0, 0, 0}, {0.01f, 0, 1}), perspective(0.9f, 1.3f, 0.05f, 30.0f));
    settings.width = 96 + int(rng() % 70);
    settings.height = 70 + int(rng() % 40);
    settings.v_alpha = float(rng() % 5) / 4.0f;
    settings.shading = strata::ShadingMode::geometry;
    settings.diagnostics = true;
  }
};

TEST(RenderPaths, PerLayerAndABufferAgreeOnEveryPixelOfRandomScenes) {
  std::size_t compared = 0, fragments = 0;
  for (unsigned seed = 1; seed <= 40; ++seed) {
    RandomScene scene(seed);
    strata::RenderResult fast, reference;
    scene.settings.path = strata::RenderPath::per_layer;
    ASSERT_TRUE(strata::render(scene.layers, scene.settings, fast).ok());
    scene.settings.path = strata::RenderPath::abuffer;
    ASSERT_TRUE(strata::render(scene.layers, scene.settings, reference).ok());
    ASSERT_EQ(fast.rgba.size(), reference.rgba.size());
    std::size_t differing = 0;
    for (std::size_t i = 0; i < fast.rgba.size(); ++i) differing += fast.rgba[i] != reference.rgba[i];
    EXPECT_EQ(differing, 0u) << "seed " << seed;
    EXPECT_EQ(fast.front_layer, reference.front_layer) << "seed " << seed;
    EXPECT_EQ(fast.fragment_count, reference.fragment_count) << "seed " << seed;
    EXPECT_EQ(fast.layer_depth, reference.layer_depth) << "seed " << seed;
    // without diagnostics the per-layer path skips back faces hidden behind the front ones
    // (nothing counts every fragment then): the image must not change
    scene.settings.path = strata::RenderPath::per_layer;
    scene.settings.diagnostics = false;
    strata::RenderResult culled;
    ASSERT_TRUE(strata::render(scene.layers, scene.settings, culled).ok());
    differing = 0;
    for (std::size_t i = 0; i < culled.rgba.size(); ++i) differing += culled.rgba[i] != reference.rgba[i];
    EXPECT_EQ(differing, 0u) << "seed " << seed << ", without diagnostics";
    compared += fast.front_layer.size();
    fragments += reference.fragments;
  }
  EXPECT_GT(fragments, compared);  // the scenes have real depth complexity
}

TEST(RenderPaths, NestedSpheresSeenFromOutsideShowEveryLayerAtTheCentre) {
  std::vector<TestMesh> meshes = {sphere(1.0f, 24, 32), sphere(0.75f, 24, 32), sphere(0.5f, 24, 32)};
  std::vector<strata::LayerView> layers(3);
  for (int i = 0; i < 3; ++i) {
    layers[std::size_t(i)].mesh = meshes[std::size_t(i)].view();
    layers[std::size_t(i)].materials = {flat(i == 0, i == 1, i == 2)};
  }
  strata::RenderSettings s;
  set_camera(s, look_at({0, -4, 0.3f}, {0, 0, 0}, {0, 0, 1}), perspective(0.7f, 1.0f, 0.1f, 20.0f));
  s.width = s.height = 128;
  s.diagnostics = true;
  for (strata::RenderPath path : {strata::RenderPath::per_layer, strata::RenderPath::abuffer}) {
    s.path = path;
    strata::RenderResult r;
    ASSERT_TRUE(strata::render(layers, s, r).ok());
    const std::size_t c = 64 * 128 + 64;
    EXPECT_EQ(r.fragment_count[c], 6u);
    EXPECT_EQ(r.front_layer[c], 0);
    const float* p = pixel(r, 64, 64);
    EXPECT_GT(p[0], 0.2f);  // all three colours mixed: red, green and blue present
    EXPECT_GT(p[1], 0.2f);
    EXPECT_GT(p[2], 0.2f);
    // the watertight outer sphere: no pixel inside its silhouette lacks its front face
    std::size_t inside = 0, missing = 0;
    for (int y = 0; y < 128; ++y)
      for (int x = 0; x < 128; ++x) {
        const std::size_t i = std::size_t(y) * 128 + x;
        if (r.fragment_count[i] == 0) continue;
        ++inside;
        missing += r.front_layer[i] != 0;
        EXPECT_EQ(r.fragment_count[i] % 2, 0u) << "closed surfaces are entered and left: " << x << ", " << y;
      }
    EXPECT_GT(inside, 1000u);
    EXPECT_EQ(missing, 0u);
  }
}

}  // namespace

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "strata/clip.hpp"
#include "strata/texture_rewrite.hpp"
#include "test_clip_fixtures.hpp"

namespace {

strata::ImageRGBA8 opaque_image(int w, int h) {
  strata::ImageRGBA8 img;
  img.width = w;
  img.height = h;
  img.pixels.resize(img.pixel_count_bytes());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      uint8_t* d = img.texel(x, y);
      d[0] = uint8_t(x * 7);
      d[1] = uint8_t(y * 11);
      d[2] = 100;
      d[3] = 255;
    }
  return img;
}

// --- an independent reference: closed square vs closed triangle by vertex containment and
// segment crossings (no separating-axis reasoning)
double orient(const double* a, const double* b, const double* c) {
  return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}
bool on_segment(const double* a, const double* b, const double* p) {
  return std::min(a[0], b[0]) <= p[0] && p[0] <= std::max(a[0], b[0]) && std::min(a[1], b[1]) <= p[1] &&
         p[1] <= std::max(a[1], b[1]);
}
bool segments_touch(const double* a, const double* b, const double* c, const double* d) {
  const double o1 = orient(a, b, c), o2 = orient(a, b, d), o3 = orient(c, d, a), o4 = orient(c, d, b);
  if (((o1 > 0 && o2 < 0) || (o1 < 0 && o2 > 0)) && ((o3 > 0 && o4 < 0) || (o3 < 0 && o4 > 0))) return true;
  return (o1 == 0 && on_segment(a, b, c)) || (o2 == 0 && on_segment(a, b, d)) || (o3 == 0 && on_segment(c, d, a)) ||
         (o4 == 0 && on_segment(c, d, b));
}
bool in_closed_triangle(const double t[3][2], const double* p) {
  const double a = orient(t[0], t[1], p), b = orient(t[1], t[2], p), c = orient(t[2], t[0], p);
  return (a >= 0 && b >= 0 && c >= 0) || (a <= 0 && b <= 0 && c <= 0);
}
bool square_touches_triangle(int x, int y, const double t[3][2]) {
  const double sq[4][2] = {{double(x), double(y)}, {x + 1.0, double(y)}, {x + 1.0, y + 1.0}, {double(x), y + 1.0}};
  for (int k = 0; k < 3; ++k)
    if (t[k][0] >= x && t[k][0] <= x + 1 && t[k][1] >= y && t[k][1] <= y + 1) return true;
  for (const auto& c : sq)
    if (in_closed_triangle(t, c)) return true;
  for (int k = 0; k < 3; ++k)
    for (int e = 0; e < 4; ++e)
      if (segments_touch(t[k], t[(k + 1) % 3], sq[e], sq[(e + 1) % 4])) return true;
  return false;
}

struct Lcg {
  uint32_t s = 777;
  float next() {
    s = s * 1664525u + 1013904223u;
    return float(s >> 8) / float(1 << 24);
  }
};

TEST(TextureRewrite, TheTexelsSetTransparentAreExactlyThoseTheInsideTrianglesTouch) {
  const int w = 37, h = 23;
  Lcg rnd;
  std::vector<float> uvs;
  for (int t = 0; t < 40; ++t)
    for (int k = 0; k < 3; ++k) {
      uvs.push_back(rnd.next());
      uvs.push_back(rnd.next());
    }
  // exact cases: a vertex on a texel corner, an edge along a texel boundary, a degenerate sliver
  const float exact[] = {3.0f / w, 4.0f / h, 6.0f / w, 4.0f / h, 3.0f / w, 7.0f / h,
                         10.5f / w, 2.0f / h, 12.5f / w, 2.0f / h, 11.5f / w, 2.0f / h};
  uvs.insert(uvs.end(), std::begin(exact), std::end(exact));
  const std::size_t n = uvs.size() / 6;
  std::vector<uint64_t> inside(n, 1);
  auto img = opaque_image(w, h);
  std::vector<float> out_uvs;
  strata::TextureRewriteStats stats;
  ASSERT_TRUE(strata::rewrite_texture(img, uvs.data(), inside.data(), n, out_uvs, stats).ok());
  EXPECT_EQ(stats.conflict_texels, 0u);
  EXPECT_FALSE(stats.tile_fallback);
  std::size_t expected_count = 0, mismatches = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      bool touched = false;
      for (std::size_t t = 0; t < n && !touched; ++t) {
        double tri[3][2];
        for (int k = 0; k < 3; ++k) {
          tri[k][0] = double(uvs[t * 6 + k * 2]) * w;
          tri[k][1] = double(uvs[t * 6 + k * 2 + 1]) * h;
        }
        touched = square_touches_triangle(x, y, tri);
      }
      expected_count += touched;
      const uint8_t* d = img.texel(x, y);
      const bool transparent = d[0] == 255 && d[1] == 255 && d[2] == 255 && d[3] == 0;
      if (transparent != touched) ++mismatches;
    }
  EXPECT_EQ(mismatches, 0u);
  EXPECT_EQ(stats.texels_rewritten, expected_count);
  EXPECT_GT(expected_count, 100u);
}

TEST(TextureRewrite, AnEdgeOnATexelBoundaryTakesTheTexelsOnBothSides) {
  // the triangle's left edge lies on x = 4: texel column 3 touches it, edges included
  const int w = 16, h = 16;
  const float uvs[] = {0.25f, 0.125f, 0.5f, 0.125f, 0.25f, 0.375f};
  const uint64_t inside[] = {1};
  auto img = opaque_image(w, h);
  std::vector<float> out;
  strata::TextureRewriteStats stats;
  ASSERT_TRUE(strata::rewrite_texture(img, uvs, inside, 1, out, stats).ok());
  EXPECT_EQ(img.texel(3, 3)[3], 0);  // left of the edge, touching it
  EXPECT_EQ(img.texel(2, 3)[3], 255);
  EXPECT_EQ(img.texel(4, 1)[3], 0);  // below the bottom edge (y = 2), touching it
  EXPECT_EQ(img.texel(4, 0)[3], 255);
}

TEST(TextureRewrite, VIsMeasuredFromTheBottomRow) {
  const int w = 8, h = 8;
  // a small triangle near uv (0.1, 0.1): texel (0, 0) of the bottom-first buffer
  const float uvs[] = {0.05f, 0.05f, 0.1f, 0.05f, 0.05f, 0.1f};
  const uint64_t inside[] = {1};
  auto img = opaque_image(w, h);
  std::vector<float> out;
  strata::TextureRewriteStats stats;
  ASSERT_TRUE(strata::rewrite_texture(img, uvs, inside, 1, out, stats).ok());
  EXPECT_EQ(stats.texels_rewritten, 1u);
  EXPECT_EQ(img.texel(0, 0)[3], 0);
  EXPECT_EQ(img.texel(0, 7)[3], 255);
}

TEST(TextureRewrite, AClipLineThroughTexelCentresIsNotAConflict) {
  // a quad split along its diagonal, which runs through the centres of the diagonal texels
  const int w = 16, h = 16;
  const float a[2] = {0.5f / w, 0.5f / h}, b[2] = {15.5f / w, 0.5f / h}, c[2] = {15.5f / w, 15.5f / h},
              d[2] = {0.5f / w, 15.5f / h};
  const float uvs[] = {a[0], a[1], b[0], b[1], c[0], c[1], a[0], a[1], c[0], c[1], d[0], d[1]};
  const uint64_t inside[] = {1, 0};
  auto img = opaque_image(w, h);
  std::vector<float> out;
  strata::TextureRewriteStats stats;
  ASSERT_TRUE(strata::rewrite_texture(img, uvs, inside, 2, out, stats).ok());
  EXPECT_EQ(stats.conflict_texels, 0u);
  EXPECT_FALSE(stats.tile_fallback);
  EXPECT_GT(stats.texels_rewritten, 100u);
}

TEST(TextureRewrite, MirroredUVsAreAConflictAndTheTileFallbackKeepsOutsideTrianglesOpaque) {
  // the two halves of a mesh share one UV island (mirrored); only one half is inside the window
  const int w = 32, h = 16;
  const float uvs[] = {0.1f, 0.1f, 0.9f, 0.1f, 0.5f, 0.9f,   // inside
                       0.1f, 0.1f, 0.5f, 0.9f, 0.9f, 0.1f,   // outside, mirrored copy
                       0.0f, 0.0f, 1.0f, 0.0f, 1.0f, 1.0f};  // outside, reaching the top edge v = 1
  const uint64_t inside[] = {1, 0, 0};
  const auto original = opaque_image(w, h);
  auto img = original;
  std::vector<float> out;
  strata::TextureRewriteStats stats;
  ASSERT_TRUE(strata::rewrite_texture(img, uvs, inside, 3, out, stats).ok());
  EXPECT_GT(stats.conflict_texels, 10u);
  EXPECT_TRUE(stats.tile_fallback);
  EXPECT_EQ(stats.texels_rewritten, 0u);
  ASSERT_EQ(img.width, w);
  ASSERT_EQ(img.height, h + strata::fallback_strip_rows);
  // the original texels are untouched
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) ASSERT_EQ(std::memcmp(img.texel(x, y), original.texel(x, y), 4), 0);
  // the inside triangle samples only transparent texels (with bilinear neighbours)
  double p[3][2];
  for (int k = 0; k < 3; ++k) {
    p[k][0] = double(out[k * 2]) * img.width;
    p[k][1] = double(out[k * 2 + 1]) * img.height;
  }
  for (int dy = -1; dy <= 1; ++dy) {
    const int y = int(std::floor(p[0][1])) + dy;
    EXPECT_EQ(img.texel(int(p[0][0]), y)[3], 0) << "row " << y;
  }
  // no outside triangle touches a transparent texel
  for (std::size_t t = 1; t < 3; ++t) {
    for (int k = 0; k < 3; ++k) {
      p[k][0] = double(out[t * 6 + k * 2]) * img.width;
      p[k][1] = double(out[t * 6 + k * 2 + 1]) * img.height;
      // and they sample the same texel positions as before
      EXPECT_NEAR(p[k][1], double(uvs[t * 6 + k * 2 + 1]) * h, 1e-4);
    }
    std::size_t touched = 0, transparent = 0;
    strata::for_each_overlapped_texel(p, img.width, img.height, [&](int x, int y) {
      ++touched;
      transparent += img.texel(x, y)[3] != 255;
    });
    EXPECT_GT(touched, 0u);
    EXPECT_EQ(transparent, 0u) << "outside triangle " << t;
  }
}

TEST(TextureRewrite, AClippedSphereRewritesOnlyAroundTheWindowWithoutConflicts) {
  const auto sphere = fixtures::uv_sphere(64, 32, 1.0f);
  const auto m = fixtures::box_matrix({0.9f, 0.2f, 0.1f}, {0.3f, 0.4f, 0.3f}, 0.5f, 0.2f);
  std::vector<strata::ClipWindow> windows;
  ASSERT_TRUE(strata::make_windows(m.data(), 1, {}, windows).ok());
  strata::ClippedMesh clipped;
  strata::ClipStats cs;
  ASSERT_TRUE(strata::clip_mesh(sphere.view(), windows, clipped, cs).ok());
  auto img = opaque_image(256, 128);
  std::vector<float> out;
  strata::TextureRewriteStats stats;
  ASSERT_TRUE(strata::rewrite_texture(img, clipped.corner_uvs.data(), clipped.tri_windows.data(),
                                      clipped.triangle_count(), out, stats)
                  .ok());
  EXPECT_EQ(stats.conflict_texels, 0u);
  EXPECT_GT(stats.texels_rewritten, 50u);
  EXPECT_LT(stats.texels_rewritten, 256u * 128u / 4u);
  // every texel centre covered by an inside triangle is transparent
  std::size_t opaque_under_window = 0;
  for (std::size_t t = 0; t < clipped.triangle_count(); ++t) {
    if (!clipped.inside(t)) continue;
    double cx = 0, cy = 0;
    for (int k = 0; k < 3; ++k) {
      cx += clipped.corner_uvs[t * 6 + k * 2] * 256.0 / 3.0;
      cy += clipped.corner_uvs[t * 6 + k * 2 + 1] * 128.0 / 3.0;
    }
    opaque_under_window += img.texel(std::min(255, int(cx)), std::min(127, int(cy)))[3] != 0;
  }
  EXPECT_EQ(opaque_under_window, 0u);
}

TEST(TextureRewrite, ALayerWithoutATextureGetsAGeneratedOneWithATransparentTile) {
  const std::vector<std::array<uint8_t, 4>> colours = {{200, 10, 10, 255}, {10, 200, 10, 255}};
  const int32_t materials[] = {0, 1, 1};
  const uint64_t inside[] = {0, 0, 1};
  strata::ImageRGBA8 img;
  std::vector<float> uvs;
  strata::TextureRewriteStats stats;
  ASSERT_TRUE(strata::generate_texture(colours, materials, inside, 3, img, uvs, stats).ok());
  EXPECT_TRUE(stats.generated);
  auto sample = [&](std::size_t t) {
    return img.texel(int(uvs[t * 6] * img.width), int(uvs[t * 6 + 1] * img.height));
  };
  EXPECT_EQ(sample(0)[0], 200);
  EXPECT_EQ(sample(0)[3], 255);
  EXPECT_EQ(sample(1)[1], 200);
  EXPECT_EQ(sample(2)[3], 0);
  EXPECT_EQ(sample(2)[0], 255);
}

TEST(TextureRewrite, ConvertsSrgbBytesExactlyAndEncodesLinearFloats) {
  const float px[8] = {0.5f, 128.0f / 255.0f, 1.0f, 0.25f, 0.5f, 0.0f, 2.0f, 1.0f};
  strata::ImageView view;
  view.rgba = px;
  view.width = 2;
  view.height = 1;
  strata::ImageRGBA8 out;
  std::size_t translucent = 0;
  ASSERT_TRUE(strata::convert_to_rgba8(view, strata::SourceEncoding::srgb, true, out, &translucent).ok());
  EXPECT_EQ(out.pixels[0], 128);
  EXPECT_EQ(out.pixels[1], 128);
  EXPECT_EQ(out.pixels[2], 255);
  EXPECT_EQ(out.pixels[3], 255);  // forced opaque
  EXPECT_EQ(translucent, 1u);
  ASSERT_TRUE(strata::convert_to_rgba8(view, strata::SourceEncoding::linear, false, out).ok());
  EXPECT_NEAR(out.pixels[0], 188, 1);  // linear 0.5 is sRGB 0.735
  EXPECT_EQ(out.pixels[3], 64);
  EXPECT_EQ(out.pixels[6], 255);  // clamped
}

TEST(TextureRewrite, NonFiniteAndOutOfRangeTexelsAreClampedInLargeImagesToo) {
  std::vector<float> px(8 * 8 * 4, 0.5f);
  px[0] = std::numeric_limits<float>::quiet_NaN();
  px[1] = -3.0f;
  px[2] = 7.0f;
  px[100] = std::numeric_limits<float>::infinity();
  strata::ImageView view;
  view.rgba = px.data();
  view.width = view.height = 8;
  strata::ImageRGBA8 out;
  ASSERT_TRUE(strata::convert_to_rgba8(view, strata::SourceEncoding::srgb, false, out).ok());
  EXPECT_EQ(out.pixels[0], 0);
  EXPECT_EQ(out.pixels[1], 0);
  EXPECT_EQ(out.pixels[2], 255);
  EXPECT_EQ(out.pixels[100], 255);
  EXPECT_EQ(out.pixels[101], 128);
}

TEST(TextureRewrite, RefusesNonFiniteUVs) {
  const float uvs[] = {0.1f, 0.1f, std::numeric_limits<float>::quiet_NaN(), 0.1f, 0.5f, 0.9f};
  const uint64_t inside[] = {1};
  auto img = opaque_image(4, 4);
  std::vector<float> out;
  strata::TextureRewriteStats stats;
  const auto s = strata::rewrite_texture(img, uvs, inside, 1, out, stats);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("triangle 0"), std::string::npos);
}

TEST(TextureRewrite, AnEightBitImageGivenAsBytesConvertsToTheBytesOfItsFloatPixels) {
  // every byte value in every channel, odd size; the floats are what Image.pixels gives for them
  const int w = 37, h = 29;
  std::vector<uint8_t> bytes(std::size_t(w) * h * 4);
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = uint8_t((i * 97 + i / 7) % 256);
  std::vector<float> floats(bytes.size());
  for (std::size_t i = 0; i < bytes.size(); ++i) floats[i] = strata::byte_to_float(bytes[i]);
  strata::ImageView from_bytes, from_floats;
  from_bytes.bytes = bytes.data();
  from_floats.rgba = floats.data();
  from_bytes.width = from_floats.width = w;
  from_bytes.height = from_floats.height = h;
  for (const auto encoding : {strata::SourceEncoding::srgb, strata::SourceEncoding::linear})
    for (const bool opaque : {false, true}) {
      strata::ImageRGBA8 a, b;
      std::size_t translucent_a = 0, translucent_b = 0;
      ASSERT_TRUE(strata::convert_to_rgba8(from_bytes, encoding, opaque, a, &translucent_a).ok());
      ASSERT_TRUE(strata::convert_to_rgba8(from_floats, encoding, opaque, b, &translucent_b).ok());
      EXPECT_EQ(a.pixels, b.pixels) << "encoding " << int(encoding) << " opaque " << opaque;
      EXPECT_EQ(translucent_a, translucent_b);
      if (encoding == strata::SourceEncoding::srgb && !opaque) EXPECT_EQ(a.pixels, bytes) << "sRGB bytes stay as they are";
    }
}

}  // namespace

// The shading model of the layer view: analytic PBR values and the normal map convention.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "render/lanes.hpp"
#include "strata/render.hpp"
#include "strata/shading.hpp"
#include "test_render_scenes.hpp"

namespace {

using namespace render_test;
using strata::shading::Vec3;

// a quad covering x, y in [-1, 1] at z = 0 facing +z, uv = ((x + 1) / 2, (y + 1) / 2), or the uv
// turned a quarter (u along +y) when `rotated`; per-corner data (loop = 3 * tri + corner)
struct Quad {
  std::vector<float> positions{-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0};
  std::vector<int32_t> triangles{0, 1, 2, 0, 2, 3};
  std::vector<float> uvs, tangents;
  explicit Quad(bool rotated = false) {
    for (int32_t v : triangles) {
      const float x = positions[std::size_t(v) * 3], y = positions[std::size_t(v) * 3 + 1];
      if (rotated) uvs.insert(uvs.end(), {(y + 1) / 2, (1 - x) / 2});
      else uvs.insert(uvs.end(), {(x + 1) / 2, (y + 1) / 2});
    }
  }
  strata::MeshView view() const {
    strata::MeshView v;
    v.positions = positions.data();
    v.vertex_count = 4;
    v.tri_vertices = triangles.data();
    v.triangle_count = 2;
    v.loop_uvs = uvs.data();
    v.loop_count = 6;
    if (!tangents.empty()) v.loop_tangents = tangents.data();
    return v;
  }
};

double srgb_decode(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }
double srgb_encode(double c) {
  c = std::min(std::max(c, 0.0), 1.0);
  return c <= 0.0031308 ? c * 12.92 : 1.055 * std::pow(c, 1 / 2.4) - 0.055;
}

// the model face-on (n = v = l = h, n.z = 1), written out from the formulas of docs/renderer.md
double expected_face_on(double base, double roughness, double metallic, double occlusion, int channel) {
  namespace sh = strata::shading;
  const double r = std::max(roughness, double(sh::min_roughness));
  const double a2 = std::pow(r * r, 2);
  const double f0 = 0.04 * (1 - metallic) + base * metallic;
  const double albedo = base * (1 - metallic);
  const double d = 1 / (3.14159265358979 * a2);  // GGX at n.h = 1
  const double vis = 0.25;                       // height-correlated Smith at n.l = n.v = 1
  const double direct = ((1 - f0) * albedo / 3.14159265358979 + f0 * d * vis) * sh::headlight_intensity;
  const float sky[3] = {sh::sky_color.x, sh::sky_color.y, sh::sky_color.z};  // n.z = 1: all sky
  return direct + double(sky[channel]) * (albedo + f0) * occlusion;
}

std::vector<float> image(int w, int h, float (*value)(int x, int y, int c)) {
  std::vector<float> px(std::size_t(w) * h * 4);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 4; ++c) px[(std::size_t(y) * w + x) * 4 + c] = value(x, y, c);
  return px;
}

strata::RenderSettings face_on_camera(int size, strata::ShadingMode shading) {
  strata::RenderSettings s;
  set_camera(s, look_at({0, 0, 3}, {0, 0, 0}, {0, 1, 0}), ortho(-1, 1, -1, 1, 0.1f, 10));
  s.width = s.height = size;
  s.shading = shading;
  return s;
}

// renders `quad` (the unit quad of tests/native/test_render_scenes.hpp unless given) with
// material `m` into `r`; true when the render succeeded
bool render_quad(const strata::MaterialView& m, const strata::RenderSettings& settings, strata::RenderResult& r,
                 const Quad& quad = Quad()) {
  std::vector<strata::LayerView> layers(1);
  layers[0].mesh = quad.view();
  layers[0].materials = {m};
  return strata::render(layers, settings, r).ok();
}

TEST(RenderPbr, ATexturedQuadGivesTheAnalyticColourOfEveryTexelWithin1Over255) {
  // 4 x 4 maps rendered at 4 x 4: each pixel centre is a texel centre, so no filtering
  constexpr int n = 4;
  const std::vector<float> base = image(n, n, [](int x, int y, int c) {
    return c == 3 ? 1.0f : float((37 * x + 53 * y + 91 * c) % 200 + 30) / 255.0f;
  });
  const std::vector<float> rough = image(n, n, [](int x, int y, int) { return 0.6f + 0.1f * float((x + y) % 4); });
  const std::vector<float> metal = image(n, n, [](int x, int y, int) { return 0.1f * float((x * 3 + y) % 4); });
  const std::vector<float> occl = image(n, n, [](int x, int y, int) { return 1.0f - 0.15f * float((x + 2 * y) % 4); });
  strata::MaterialView m;
  m.base_color = {base.data(), n, n, true};
  m.base_color_factor[0] = 0.9f, m.base_color_factor[1] = 1.0f, m.base_color_factor[2] = 0.8f;
  m.roughness = {rough.data(), n, n, false};
  m.roughness_factor = 1.0f;
  m.metallic = {metal.data(), n, n, false};
  m.metallic_factor = 1.0f;
  m.occlusion = {occl.data(), n, n, false};
  strata::RenderResult r;
  ASSERT_TRUE(render_quad(m, face_on_camera(n, strata::ShadingMode::pbr), r));
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const std::size_t t = (std::size_t(y) * n + x) * 4;
      for (int c = 0; c < 3; ++c) {
        const double b = srgb_decode(base[t + c]) * m.base_color_factor[c];
        const double linear = expected_face_on(b, rough[t], metal[t], occl[t], c);
        ASSERT_LT(linear, 1.0) << "the test would hit clamping";
        EXPECT_NEAR(pixel(r, x, y)[c], srgb_encode(linear), 1.0 / 255.0) << x << ", " << y << " channel " << c;
        EXPECT_NEAR(pixel(r, x, y)[c], srgb_encode(linear), 1e-4) << "much closer than 1/255 in fact";
      }
      EXPECT_EQ(pixel(r, x, y)[3], 1.0f);
    }
  // geometry-only shading ignores every texture: the factors alone
  ASSERT_TRUE(render_quad(m, face_on_camera(n, strata::ShadingMode::geometry), r));
  EXPECT_NEAR(pixel(r, 1, 2)[0], srgb_encode(expected_face_on(0.9, 1.0, 1.0, 1.0, 0)), 1e-4);
}

TEST(RenderPbr, OneOrmImageFeedsOcclusionRoughnessAndMetallicFromItsChannels) {
  constexpr int n = 4;
  // glTF's packing: occlusion in R, roughness in G, metallic in B
  const std::vector<float> orm = image(n, n, [](int x, int y, int c) {
    const float values[4] = {1.0f - 0.1f * float(x), 0.6f + 0.1f * float(y), 0.05f * float(x + y), 1.0f};
    return values[c];
  });
  strata::MaterialView m = flat(0.5f, 0.4f, 0.3f, 1.0f, 1.0f);
  m.roughness = m.metallic = m.occlusion = {orm.data(), n, n, false};
  m.occlusion_channel = 0, m.roughness_channel = 1, m.metallic_channel = 2;
  strata::RenderResult r;
  ASSERT_TRUE(render_quad(m, face_on_camera(n, strata::ShadingMode::pbr), r));
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const float* t = orm.data() + (std::size_t(y) * n + x) * 4;
      for (int c = 0; c < 3; ++c) {
        const double linear = expected_face_on(m.base_color_factor[c], t[1], t[2], t[0], c);
        EXPECT_NEAR(pixel(r, x, y)[c], srgb_encode(linear), 1e-4) << x << ", " << y << " channel " << c;
      }
    }
}

TEST(RenderPbr, TexturesBlendBilinearlyInsideAndAcrossTheRepeatSeamWhateverTheOtherMapsSizes) {
  // a 16 x 2 base colour map (linear) rendered 32 pixels wide: pixel i samples x = i / 2 - 0.25,
  // between two texels, and pixels 0 and 31 between the last texel and the first (repeat)
  constexpr int w = 16, h = 2, size = 32;
  const std::vector<float> base = image(w, h, [](int x, int y, int c) {
    return c == 3 ? 1.0f : float((29 * x + 13 * y + 61 * c) % 97 + 40) / 255.0f;
  });
  // flat normal maps (the mesh's normal): of the base colour's size (sampled with it) and of another
  const std::vector<float> flat_same = image(w, h, [](int, int, int c) { return c == 2 || c == 3 ? 1.0f : 0.5f; });
  const std::vector<float> flat_other = image(3, 5, [](int, int, int c) { return c == 2 || c == 3 ? 1.0f : 0.5f; });
  for (int normal_map = 0; normal_map < 3; ++normal_map) {
    strata::MaterialView m = flat(1.0f, 1.0f, 1.0f, 0.5f, 0.0f);
    m.base_color = {base.data(), w, h, false};
    if (normal_map == 1) m.normal = {flat_same.data(), w, h, false};
    if (normal_map == 2) m.normal = {flat_other.data(), 3, 5, false};
    strata::RenderResult r;
    ASSERT_TRUE(render_quad(m, face_on_camera(size, strata::ShadingMode::pbr), r));
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        const double fx = (x + 0.5) / size * w - 0.5, fy = (y + 0.5) / size * h - 0.5;
        const int x0 = int(std::floor(fx)), y0 = int(std::floor(fy));
        const double ax = fx - x0, ay = fy - y0;
        auto texel = [&](int tx, int ty, int c) {
          return double(base[(std::size_t((ty + h) % h) * w + std::size_t((tx + w) % w)) * 4 + c]);
        };
        for (int c = 0; c < 3; ++c) {
          const double bottom = texel(x0, y0, c) * (1 - ax) + texel(x0 + 1, y0, c) * ax;
          const double top = texel(x0, y0 + 1, c) * (1 - ax) + texel(x0 + 1, y0 + 1, c) * ax;
          const double linear = expected_face_on(bottom * (1 - ay) + top * ay, 0.5, 0.0, 1.0, c);
          EXPECT_NEAR(pixel(r, x, y)[c], srgb_encode(linear), 1e-4) << x << ", " << y << " channel " << c
                                                                      << " normal map " << normal_map;
        }
      }
  }
}

TEST(RenderNormalMap, TangentSpaceFollowsBlendersConventionRedAlongUGreenAlongV) {
  using strata::shading::perturb_normal;
  const float s = std::sin(0.5f), c = std::cos(0.5f);
  const float red[3] = {0.5f + 0.5f * s, 0.5f, 0.5f + 0.5f * c};
  const float green[3] = {0.5f, 0.5f + 0.5f * s, 0.5f + 0.5f * c};
  const Vec3 n{0, 0, 1}, t{1, 0, 0};
  const Vec3 a = perturb_normal(n, t, 1.0f, red, 1.0f);
  EXPECT_NEAR(a.x, s, 1e-5f);
  EXPECT_NEAR(a.y, 0, 1e-5f);
  EXPECT_NEAR(a.z, c, 1e-5f);
  const Vec3 b = perturb_normal(n, t, 1.0f, green, 1.0f);  // green = +V = cross(n, t)
  EXPECT_NEAR(b.y, s, 1e-5f);
  const Vec3 mirrored = perturb_normal(n, t, -1.0f, green, 1.0f);  // mirrored UVs flip the bitangent
  EXPECT_NEAR(mirrored.y, -s, 1e-5f);
  const Vec3 flat_map = perturb_normal(n, t, 1.0f, red, 0.0f);  // strength 0: the mesh normal
  EXPECT_NEAR(flat_map.z, 1.0f, 1e-6f);
}

// a 16 x 16 perspective view of the quad from `eye`, world +Z up
strata::RenderSettings seen_from(Vec3 eye, strata::ShadingMode shading) {
  strata::RenderSettings s;
  set_camera(s, look_at(eye, {0, 0, 0}, {0, 0, 1}), perspective(0.5f, 1.0f, 0.1f, 20.0f));
  s.width = s.height = 16;
  s.shading = shading;
  return s;
}

// centre pixel brightness of the quad with a uniform normal map tilted towards +u (sign +1)
// or -u (sign -1), seen from `eye`
float tilted_brightness(const Quad& quad, float sign, Vec3 eye) {
  const std::vector<float> map = image(2, 2, [](int, int, int c) { return c == 3 ? 1.0f : 0.0f; });
  std::vector<float> nm = map;
  for (std::size_t i = 0; i < nm.size(); i += 4) {
    nm[i] = 0.5f + 0.5f * std::sin(0.6f) * sign;
    nm[i + 1] = 0.5f;
    nm[i + 2] = 0.5f + 0.5f * std::cos(0.6f);
  }
  strata::MaterialView m = flat(0.7f, 0.7f, 0.7f, 0.7f);
  m.normal = {nm.data(), 2, 2, false};
  strata::RenderResult r;
  EXPECT_TRUE(render_quad(m, seen_from(eye, strata::ShadingMode::normal_map), r, quad));
  return pixel(r, 8, 8)[0];
}

TEST(RenderNormalMap, ABumpTiltedAlongUFacesACameraOnThatSideInEveryTangentSource) {
  // uv u along +x, tangents derived from the uv map
  const Quad plain;
  EXPECT_GT(tilted_brightness(plain, +1, {3, 0.01f, 4}), tilted_brightness(plain, -1, {3, 0.01f, 4}) + 0.1f);
  // uv turned a quarter: u runs along +y, so the same map tilts towards +y
  const Quad rotated(true);
  EXPECT_GT(tilted_brightness(rotated, +1, {0.01f, 3, 4}), tilted_brightness(rotated, -1, {0.01f, 3, 4}) + 0.1f);
  // Blender's tangents (xyz + bitangent sign per corner) give the same result as derived ones
  Quad given(true);
  for (int corner = 0; corner < 6; ++corner) given.tangents.insert(given.tangents.end(), {0, 1, 0, 1});
  EXPECT_NEAR(tilted_brightness(given, +1, {0.01f, 3, 4}), tilted_brightness(rotated, +1, {0.01f, 3, 4}), 1e-5f);
}

// the centre pixel of the quad under a uniform normal map tilted towards +u at `strength` (no
// map when strength < -1), seen from the +u side
float mapped_brightness(float strength, strata::ShadingMode shading = strata::ShadingMode::normal_map) {
  std::vector<float> nm = image(2, 2, [](int, int, int c) {
    const float texel[4] = {0.5f + 0.5f * std::sin(0.6f), 0.5f, 0.5f + 0.5f * std::cos(0.6f), 1.0f};
    return texel[c];
  });
  strata::MaterialView m = flat(0.7f, 0.7f, 0.7f, 0.7f);
  if (strength >= -1) m.normal = {nm.data(), 2, 2, false};
  m.normal_strength = strength;
  strata::RenderResult r;
  EXPECT_TRUE(render_quad(m, seen_from({3, 0.01f, 4}, shading), r));
  return pixel(r, 8, 8)[0];
}

TEST(RenderNormalMap, StrengthOneZeroAndBetweenMatchTheBlendOfTheModel) {
  // strength 1 (the map's normal, no blend) is the limit of the blend near 1
  EXPECT_NEAR(mapped_brightness(1.0f), mapped_brightness(0.99999f), 1e-4f);
  // strength 0 is the mesh's normal: as without a map, and as geometry shading
  const float unmapped = mapped_brightness(-2.0f);
  EXPECT_NEAR(mapped_brightness(0.0f), unmapped, 1e-5f);
  EXPECT_NEAR(mapped_brightness(0.0f, strata::ShadingMode::geometry), unmapped, 1e-6f);
  EXPECT_NEAR(mapped_brightness(1.0f, strata::ShadingMode::geometry), unmapped, 1e-6f);
  // the tilt towards the camera brightens the quad, more at full strength
  EXPECT_GT(mapped_brightness(0.5f), unmapped + 0.02f);
  EXPECT_GT(mapped_brightness(1.0f), mapped_brightness(0.5f) + 0.02f);
}

TEST(RenderShading, SrgbTransferRoundTripsAndHitsTheStandardPoints) {
  using namespace strata::shading;
  EXPECT_FLOAT_EQ(linear_to_srgb(0.0f), 0.0f);
  EXPECT_FLOAT_EQ(linear_to_srgb(1.0f), 1.0f);
  EXPECT_NEAR(srgb_to_linear(0.5f), 0.21404f, 1e-5f);
  for (float v = 0; v <= 1.0f; v += 0.01f) EXPECT_NEAR(linear_to_srgb(srgb_to_linear(v)), v, 1e-5f);
}

// the largest error of a lanes function against `exact` over one float in 61 of [from, to)
// (millions of values: every exponent, mantissa patterns throughout), relative where `relative`
template <class Lanes, class Exact>
double worst_error(Lanes&& lanes_function, Exact&& exact, float from, float to, bool relative) {  // from > 0
  using namespace strata::render_internal;
  double worst = 0;
  float lanes[group];
  std::size_t filled = 0;
  auto check = [&] {
    const Float8 result = lanes_function(load8(lanes));
    for (std::size_t i = 0; i < filled; ++i) {
      const double e = exact(lanes[i]), error = std::fabs(double(result[i]) - e);
      worst = std::max(worst, relative ? error / std::max(std::fabs(e), 1e-30) : error);
    }
    filled = 0;
  };
  for (float c = from; c < to;) {
    lanes[filled++] = c;
    if (filled == group) check();
    uint32_t bits;  // positive floats are ordered as their bits: the 61st next float
    std::memcpy(&bits, &c, sizeof bits);
    bits += 61;
    std::memcpy(&c, &bits, sizeof c);
  }
  check();
  return worst;
}

TEST(RenderShading, TheRenderersVectorSrgbEncodeMatchesTheCurveEverywhere) {
  using namespace strata::render_internal;
  auto curve = [](double c) {  // IEC 61966-2-1, in double
    c = std::min(std::max(c, 0.0), 1.0);
    return c <= 0.0031308 ? c * 12.92 : 1.055 * std::pow(c, 1 / 2.4) - 0.055;
  };
  // the table it replaced was good to 2e-5; 8-bit output needs 2e-3
  EXPECT_LT(worst_error([](Float8 c) { return encode_srgb(c); }, curve, 1e-12f, 1.5f, false), 1e-6);
  // no input gives NaN or leaves [0, 1]: zero, negatives and NaN are black, beyond 1 white
  const float special[group] = {0.0f, -0.0f, -1.0f, std::nanf(""), 1.0f, INFINITY, -INFINITY, 1e30f};
  const Float8 encoded = encode_srgb(load8(special));
  const float expected[group] = {0, 0, 0, 0, 1, 1, 0, 1};
  for (std::size_t i = 0; i < group; ++i) EXPECT_EQ(encoded[i], expected[i]) << "input " << special[i];
}

TEST(RenderShading, TheRenderersVectorSrgbDecodeMatchesTheCurveEverywhere) {
  using namespace strata::render_internal;
  auto curve = [](double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); };
  // relative error, also above 1 (the curve continues: values over 1 are kept, not clipped); the
  // bound is the float rounding of log2 near 40, the table it replaced was good to about 1e-5
  EXPECT_LT(worst_error([](Float8 c) { return decode_srgb(c); }, curve, 1e-12f, 40.0f, true), 2e-6);
  const float special[group] = {0.0f, -0.0f, -1.0f, std::nanf(""), 1.0f, INFINITY, -INFINITY, 1e30f};
  const Float8 decoded = decode_srgb(load8(special));
  const float expected[group] = {0, 0, 0, 0, 1, INFINITY, 0, INFINITY};
  for (std::size_t i = 0; i < group; ++i) EXPECT_FLOAT_EQ(decoded[i], expected[i]) << "input " << special[i];
}

TEST(RenderPbr, EightBitMapsGivenAsBytesRenderToTheBitsOfTheirFloatPixels) {
  // Render Layer View reads an 8-bit image file as its bytes where the live view has Blender's
  // float pixels (byte / 255): both must give the same image, bit for bit, on both paths, with
  // the repeat seam crossed (uvs up to 2.3) and every way the maps share a sampling pass
  const int w = 19, h = 13, size = 41;
  auto bytes_of = [](int width, int height, int seed) {
    std::vector<uint8_t> b(std::size_t(width) * height * 4);
    for (std::size_t i = 0; i < b.size(); ++i) b[i] = uint8_t((i * 131 + std::size_t(seed) * 17 + i / 5) % 256);
    return b;
  };
  auto floats_of = [](const std::vector<uint8_t>& b) {
    std::vector<float> f(b.size());
    for (std::size_t i = 0; i < b.size(); ++i) f[i] = strata::byte_to_float(b[i]);
    return f;
  };
  const std::vector<uint8_t> base = bytes_of(w, h, 1), normal = bytes_of(w, h, 2), orm = bytes_of(7, 5, 3);
  const std::vector<float> base_f = floats_of(base), normal_f = floats_of(normal), orm_f = floats_of(orm);
  Quad quad(true);
  for (float& uv : quad.uvs) uv = uv * 2.3f - 0.4f;
  for (int variant = 0; variant < 3; ++variant)  // all bytes; bytes base + float normal; sRGB data map
    for (const auto path : {strata::RenderPath::per_layer, strata::RenderPath::abuffer}) {
      auto material = [&](bool as_bytes) {
        strata::MaterialView m = flat(1.0f, 1.0f, 1.0f, 1.0f, 1.0f);
        auto view = [&](const std::vector<uint8_t>& b, const std::vector<float>& f, int width, int height, bool srgb,
                        bool bytes) {
          strata::ImageView v;
          v.width = width, v.height = height, v.srgb = srgb;
          if (bytes) v.bytes = b.data();
          else v.rgba = f.data();
          return v;
        };
        m.base_color = view(base, base_f, w, h, true, as_bytes);
        m.normal = view(normal, normal_f, w, h, false, as_bytes && variant != 1);
        m.roughness = m.metallic = m.occlusion = view(orm, orm_f, 7, 5, variant == 2, as_bytes);
        m.occlusion_channel = 0, m.roughness_channel = 1, m.metallic_channel = 2;
        return m;
      };
      strata::RenderSettings settings = face_on_camera(size, strata::ShadingMode::pbr);
      settings.path = path;
      strata::RenderResult from_bytes, from_floats;
      ASSERT_TRUE(render_quad(material(true), settings, from_bytes, quad));
      ASSERT_TRUE(render_quad(material(false), settings, from_floats, quad));
      ASSERT_EQ(from_bytes.rgba.size(), from_floats.rgba.size());
      EXPECT_EQ(std::memcmp(from_bytes.rgba.data(), from_floats.rgba.data(), from_bytes.rgba.size() * sizeof(float)), 0)
          << "variant " << variant << " path " << int(path);
      float spread = 0;  // the maps were sampled: the image is not one flat colour
      for (std::size_t i = 0; i < from_bytes.rgba.size(); i += 4)
        spread = std::max(spread, std::fabs(from_bytes.rgba[i] - from_bytes.rgba[0]));
      EXPECT_GT(spread, 0.1f);
    }
}

}  // namespace

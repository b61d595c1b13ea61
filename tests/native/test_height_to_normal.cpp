// Height map -> tangent-space normal map: analytic height fields give their analytic normals, with
// Blender's tangent convention (+X along U, +Y along V, rows bottom first), also through a file.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "strata/height_to_normal.hpp"
#include "strata/image_io.hpp"

namespace {

constexpr double pi = 3.14159265358979323846;

struct Normal {
  double x, y, z;
};

Normal decode(const std::vector<float>& rgba, int width, int x, int y) {
  const float* p = rgba.data() + (static_cast<std::size_t>(y) * width + x) * 4;
  return {2.0 * p[0] - 1.0, 2.0 * p[1] - 1.0, 2.0 * p[2] - 1.0};
}

Normal analytic(double dhdu, double dhdv, double strength) {
  const double x = -strength * dhdu, y = -strength * dhdv;
  const double len = std::sqrt(x * x + y * y + 1.0);
  return {x / len, y / len, 1.0 / len};
}

template <class F>
std::vector<float> field(int width, int height, double tu, double tv, F&& h) {
  std::vector<float> values(static_cast<std::size_t>(width) * height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) values[static_cast<std::size_t>(y) * width + x] = float(h(x * tu, y * tv));
  return values;
}

TEST(HeightToNormal, ParaboloidGivesAnalyticNormalsInTheInterior) {
  // central differences are exact for a quadratic, so only float rounding remains
  const int w = 64, h = 48;
  const double tu = 0.01, tv = 0.02, a = 3.0, cu = 0.3, cv = 0.5, strength = 1.5;
  const auto heights =
      field(w, h, tu, tv, [&](double u, double v) { return a * ((u - cu) * (u - cu) + (v - cv) * (v - cv)); });
  std::vector<float> rgba;
  ASSERT_TRUE(strata::height_to_normal(heights.data(), w, h, tu, tv, strength, rgba).ok());
  ASSERT_EQ(rgba.size(), std::size_t(w) * h * 4);
  for (int y = 1; y + 1 < h; ++y)
    for (int x = 1; x + 1 < w; ++x) {
      const Normal n = decode(rgba, w, x, y);
      const Normal e = analytic(2 * a * (x * tu - cu), 2 * a * (y * tv - cv), strength);
      ASSERT_NEAR(n.x, e.x, 2e-4) << x << "," << y;
      ASSERT_NEAR(n.y, e.y, 2e-4) << x << "," << y;
      ASSERT_NEAR(n.z, e.z, 2e-4) << x << "," << y;
    }
  EXPECT_FLOAT_EQ(rgba[3], 1.0f);
}

TEST(HeightToNormal, SineBumpsGiveAnalyticNormalsWithinDiscretisationError) {
  // wavelength 32 texels: central differences underestimate the slope by (k t)^2 / 6 < 0.7 %
  const int w = 128, h = 128;
  const double t = 0.05, amplitude = 0.2, k = 2 * pi / (32 * t);
  const auto heights =
      field(w, h, t, t, [&](double u, double v) { return amplitude * std::sin(k * u) * std::cos(k * v); });
  std::vector<float> rgba;
  ASSERT_TRUE(strata::height_to_normal(heights.data(), w, h, t, t, 1.0, rgba).ok());
  double worst = 0.0;
  for (int y = 1; y + 1 < h; ++y)
    for (int x = 1; x + 1 < w; ++x) {
      const double u = x * t, v = y * t;
      const Normal e = analytic(amplitude * k * std::cos(k * u) * std::cos(k * v),
                                -amplitude * k * std::sin(k * u) * std::sin(k * v), 1.0);
      const Normal n = decode(rgba, w, x, y);
      worst = std::max({worst, std::fabs(n.x - e.x), std::fabs(n.y - e.y), std::fabs(n.z - e.z)});
    }
  EXPECT_LT(worst, 0.01);
}

TEST(HeightToNormal, SurfaceRisingAlongUAndVTiltsTowardsMinusUAndMinusV) {
  // Blender's Normal Map node: red +U (tangent), green +V (bitangent); row 0 is the bottom (v = 0)
  const int w = 8, h = 8;
  const auto rising_u = field(w, h, 1.0, 1.0, [](double u, double) { return 0.5 * u; });
  const auto rising_v = field(w, h, 1.0, 1.0, [](double, double v) { return 0.5 * v; });
  std::vector<float> nu, nv;
  ASSERT_TRUE(strata::height_to_normal(rising_u.data(), w, h, 1.0, 1.0, 1.0, nu).ok());
  ASSERT_TRUE(strata::height_to_normal(rising_v.data(), w, h, 1.0, 1.0, 1.0, nv).ok());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const Normal a = decode(nu, w, x, y), b = decode(nv, w, x, y);
      EXPECT_NEAR(a.x, -0.5 / std::sqrt(1.25), 1e-5);
      EXPECT_NEAR(a.y, 0.0, 1e-6);
      EXPECT_NEAR(b.x, 0.0, 1e-6);
      EXPECT_NEAR(b.y, -0.5 / std::sqrt(1.25), 1e-5);
    }
}

TEST(HeightToNormal, PhysicalScaleChangesTheSlope) {
  // the same pixels over a surface twice as large are half as steep
  const int w = 16, h = 16;
  const auto heights = field(w, h, 1.0, 1.0, [](double u, double) { return 0.1 * u; });
  std::vector<float> small, large;
  ASSERT_TRUE(strata::height_to_normal(heights.data(), w, h, 0.01, 0.01, 1.0, small).ok());
  ASSERT_TRUE(strata::height_to_normal(heights.data(), w, h, 0.02, 0.02, 1.0, large).ok());
  const Normal s = decode(small, w, 8, 8), l = decode(large, w, 8, 8);
  EXPECT_NEAR(s.x / s.z, -10.0, 1e-3);
  EXPECT_NEAR(l.x / l.z, -5.0, 1e-3);
}

TEST(HeightToNormal, HeightMapReadFromAFileKeepsItsRowOrder) {
  // a height map rising towards the top of the picture, written and read through OpenImageIO
  const int w = 16, h = 16;
  std::vector<float> rgba(std::size_t(w) * h * 4, 1.0f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) rgba[(std::size_t(y) * w + x) * 4 + c] = float(y) / (h - 1);
  const std::string path = ::testing::TempDir() + "strata_height_ramp.exr";
  ASSERT_TRUE(strata::write_image_float(path, rgba.data(), w, h).ok());
  strata::ImageFile image;
  ASSERT_TRUE(strata::read_image(path, image).ok());
  std::remove(path.c_str());
  std::vector<float> heights(std::size_t(w) * h);
  for (std::size_t i = 0; i < heights.size(); ++i) heights[i] = image.rgba[4 * i];
  std::vector<float> normals;
  ASSERT_TRUE(strata::height_to_normal(heights.data(), w, h, 1.0 / w, 1.0 / h, 0.1, normals).ok());
  const Normal n = decode(normals, w, 8, 8);
  EXPECT_LT(n.y, -0.1);  // rising towards +V tilts the normal towards -V
  EXPECT_NEAR(n.x, 0.0, 1e-3);
}

TEST(HeightToNormal, NonPositiveTexelSizeAndMissingValuesAreRefused) {
  const float one = 0.0f;
  std::vector<float> out;
  EXPECT_EQ(strata::height_to_normal(&one, 1, 1, 0.0, 1.0, 1.0, out).code(), strata::StatusCode::invalid_input);
  EXPECT_EQ(strata::height_to_normal(&one, 1, 1, 1.0, -1.0, 1.0, out).code(), strata::StatusCode::invalid_input);
  EXPECT_EQ(strata::height_to_normal(nullptr, 4, 4, 1.0, 1.0, 1.0, out).code(), strata::StatusCode::invalid_input);
  EXPECT_EQ(strata::height_to_normal(&one, 0, 1, 1.0, 1.0, 1.0, out).code(), strata::StatusCode::invalid_input);
}

}  // namespace

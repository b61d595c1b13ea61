// Synthetic RTIs for the tests: a known height field lit by a dome of lights, fitted the way RTI
// builders fit (least squares on the basis), or constructed exactly from the normals.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "strata/rti.hpp"

namespace rti_test {

constexpr double pi = 3.14159265358979323846;

struct Surface {
  int width = 0, height = 0;
  std::vector<std::array<double, 3>> normal;  // unit, image frame
  std::vector<std::array<double, 3>> albedo;  // in (0, 1)
};

// a low dome with ripples; slopes stay below about 35 degrees
inline Surface make_surface(int width, int height) {
  Surface s;
  s.width = width;
  s.height = height;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const double u = (x + 0.5) / width - 0.5, v = (y + 0.5) / height - 0.5;
      // h = 0.25 * cos(pi u) cos(pi v) * width + 0.6 sin(6 pi u) (in pixels): analytic slopes
      const double dhdu = -0.18 * pi * std::sin(pi * u) * std::cos(pi * v) + 0.05 * 6 * pi * std::cos(6 * pi * u) * 0.3;
      const double dhdv = -0.18 * pi * std::cos(pi * u) * std::sin(pi * v);
      const double len = std::sqrt(dhdu * dhdu + dhdv * dhdv + 1.0);
      s.normal.push_back({-dhdu / len, -dhdv / len, 1.0 / len});
      s.albedo.push_back({0.25 + 0.6 * (x % 16) / 16.0, 0.3 + 0.5 * (y % 8) / 8.0, 0.7 - 0.4 * u});
    }
  return s;
}

// a dome of lights as RTI captures use: rings at 15..75 degrees elevation
inline std::vector<std::array<double, 3>> dome_lights() {
  std::vector<std::array<double, 3>> lights;
  const double elevations[] = {15, 27, 39, 51, 63, 75, 87};
  const int counts[] = {16, 14, 12, 10, 8, 6, 1};
  for (int r = 0; r < 7; ++r)
    for (int k = 0; k < counts[r]; ++k) {
      const double e = elevations[r] * pi / 180.0, a = 2.0 * pi * (k + 0.5 * (r % 2)) / counts[r];
      lights.push_back({std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e)});
    }
  return lights;
}

// (A^T A)^-1 A^T for a K x n matrix A (row-major), by Gauss-Jordan
inline std::vector<double> pseudo_inverse(const std::vector<double>& a, int k, int n) {
  std::vector<double> m(n * 2 * n, 0.0);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j)
      for (int r = 0; r < k; ++r) m[i * 2 * n + j] += a[r * n + i] * a[r * n + j];
    m[i * 2 * n + n + i] = 1.0;
  }
  for (int c = 0; c < n; ++c) {
    int p = c;
    for (int r = c + 1; r < n; ++r)
      if (std::fabs(m[r * 2 * n + c]) > std::fabs(m[p * 2 * n + c])) p = r;
    for (int j = 0; j < 2 * n; ++j) std::swap(m[c * 2 * n + j], m[p * 2 * n + j]);
    const double d = m[c * 2 * n + c];
    for (int j = 0; j < 2 * n; ++j) m[c * 2 * n + j] /= d;
    for (int r = 0; r < n; ++r)
      if (r != c) {
        const double f = m[r * 2 * n + c];
        for (int j = 0; j < 2 * n; ++j) m[r * 2 * n + j] -= f * m[c * 2 * n + j];
      }
  }
  std::vector<double> out(n * k, 0.0);  // n x K
  for (int i = 0; i < n; ++i)
    for (int r = 0; r < k; ++r)
      for (int j = 0; j < n; ++j) out[i * k + r] += m[i * 2 * n + n + j] * a[r * n + j];
  return out;
}

// Lambertian captures of the surface under the dome, fitted by least squares like an RTI builder
inline strata::Rti fit_rti(const Surface& s, strata::RtiBasis basis, strata::RtiColor color, int terms) {
  strata::Rti rti;
  rti.width = s.width;
  rti.height = s.height;
  rti.basis = basis;
  rti.color = color;
  rti.terms = terms;
  const auto lights = dome_lights();
  const int k = static_cast<int>(lights.size());
  std::vector<double> a(k * terms);
  for (int r = 0; r < k; ++r) {
    float l[3] = {float(lights[r][0]), float(lights[r][1]), float(lights[r][2])};
    float w[9];
    strata::rti_weights(basis, terms, l, w);
    for (int t = 0; t < terms; ++t) a[r * terms + t] = w[t];
  }
  const std::vector<double> pinv = pseudo_inverse(a, k, terms);
  const std::size_t pixels = rti.pixel_count();
  rti.coefficients.resize(pixels * rti.stride());
  if (color == strata::RtiColor::lrgb) rti.rgb.resize(pixels * 3);
  std::vector<double> obs(k);
  for (std::size_t i = 0; i < pixels; ++i) {
    const auto& n = s.normal[i];
    for (int f = 0; f < rti.functions(); ++f) {
      const double rho = color == strata::RtiColor::rgb ? s.albedo[i][f] : 1.0;
      for (int r = 0; r < k; ++r)
        obs[r] = rho * std::max(0.0, n[0] * lights[r][0] + n[1] * lights[r][1] + n[2] * lights[r][2]);
      for (int t = 0; t < terms; ++t) {
        double c = 0;
        for (int r = 0; r < k; ++r) c += pinv[t * k + r] * obs[r];
        rti.coefficients[i * rti.stride() + f * terms + t] = float(c);
      }
    }
    if (color == strata::RtiColor::lrgb)
      for (int c = 0; c < 3; ++c) rti.rgb[i * 3 + c] = float(s.albedo[i][c]);
  }
  return rti;
}

// a PTM whose biquadratic peaks exactly at each pixel's normal: rho * (1 - k |(u, v) - n_xy|^2)
inline strata::Rti exact_ptm(const Surface& s, strata::RtiColor color) {
  strata::Rti rti;
  rti.width = s.width;
  rti.height = s.height;
  rti.basis = strata::RtiBasis::ptm;
  rti.color = color;
  rti.terms = 6;
  const std::size_t pixels = rti.pixel_count();
  rti.coefficients.resize(pixels * rti.stride());
  if (color == strata::RtiColor::lrgb) rti.rgb.resize(pixels * 3);
  const double k = 0.5;
  for (std::size_t i = 0; i < pixels; ++i) {
    const double nu = s.normal[i][0], nv = s.normal[i][1];
    for (int f = 0; f < rti.functions(); ++f) {
      const double rho = color == strata::RtiColor::rgb ? s.albedo[i][f] : 1.0;
      float* a = rti.coefficients.data() + i * rti.stride() + f * 6;
      a[0] = float(-k * rho);
      a[1] = float(-k * rho);
      a[2] = 0.0f;
      a[3] = float(2 * k * nu * rho);
      a[4] = float(2 * k * nv * rho);
      a[5] = float(rho * (1.0 - k * (nu * nu + nv * nv)));
    }
    if (color == strata::RtiColor::lrgb)
      for (int c = 0; c < 3; ++c) rti.rgb[i * 3 + c] = float(s.albedo[i][c]);
  }
  return rti;
}

inline double angle_degrees(const std::array<float, 3>& a, const std::array<double, 3>& b) {
  const double la = std::sqrt(double(a[0]) * a[0] + double(a[1]) * a[1] + double(a[2]) * a[2]);
  double d = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / la;
  d = std::max(-1.0, std::min(1.0, d));
  return std::acos(d) * 180.0 / pi;
}

inline std::string temp_path(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "strata_rti_tests";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

// largest difference between relighting `read_back` (through the relight call) and evaluating
// `original` directly
inline double relit_difference(const strata::Rti& read_back, const strata::Rti& original, const float light[3]) {
  strata::RelightParams params;
  params.light = {light[0], light[1], light[2]};
  std::vector<float> rgba;
  EXPECT_TRUE(strata::rti_relight(read_back, params, rgba).ok());
  double worst = 0;
  for (std::size_t i = 0; i < original.pixel_count(); ++i) {
    float rgb[3];
    strata::rti_evaluate(original, i, light, rgb);
    for (int c = 0; c < 3; ++c) {
      const float expected = std::min(1.0f, std::max(0.0f, rgb[c]));
      worst = std::max(worst, double(std::fabs(rgba[i * 4 + c] - expected)));
    }
    EXPECT_EQ(rgba[i * 4 + 3], 1.0f);
  }
  return worst;
}

inline const float lights_to_check[][3] = {{0, 0, 1}, {0.5f, 0.2f, 0.84f}, {-0.7f, 0.1f, 0.7f}, {0.1f, -0.8f, 0.59f}};

}  // namespace rti_test

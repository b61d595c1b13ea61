// RTI evaluation: relighting, normals, albedo and the viewing modes cultural-heritage users rely on.
// Keep in sync with shaders/strata_rti_lib.glsl (the same basis and modes for the GPU layer view).
//
// PTM: L(lu, lv) = a0 lu^2 + a1 lv^2 + a2 lu lv + a3 lu + a4 lv + a5 (Malzbender et al., 2001).
// HSH: the 2nd/3rd order hemispherical harmonics of Gautron et al. (2004) in RTIViewer's order,
// in the light's polar angle theta (from +z, kept below 90 degrees) and azimuth phi.
// Normals are the light direction of maximum luminance; specular enhancement and diffuse gain
// follow the PTM paper, written for any basis through that normal.
#include <algorithm>
#include <cmath>
#include <memory>
#include <thread>
#include <vector>

#include "strata/rti.hpp"

namespace strata {
namespace {

constexpr double pi = 3.14159265358979323846;

void normalise_light(const float in[3], double& x, double& y, double& z) {
  x = in[0];
  y = in[1];
  z = std::max(0.0f, in[2]);
  double len = std::sqrt(x * x + y * y + z * z);
  if (!(len > 1e-12) || !std::isfinite(len)) {
    x = y = 0.0;
    z = 1.0;
    return;
  }
  x /= len;
  y /= len;
  z /= len;
}

// written without trigonometry (cos/sin of phi from x, y; cos theta = z), the same values as
// the polar form in the GLSL twin; theta stays below 90 - 0.57 degrees as in RTIViewer
void hsh_weights(int terms, double x, double y, double z, float* w) {
  const double ct = std::max(std::min(z, 1.0), std::sin(0.01)), ct2 = ct * ct;
  const double rho = std::sqrt(x * x + y * y);
  const double cp = rho > 1e-12 ? x / rho : 1.0, sp = rho > 1e-12 ? y / rho : 0.0;
  const double s = std::sqrt(std::max(0.0, ct - ct2));
  w[0] = float(1.0 / std::sqrt(2.0 * pi));
  w[1] = float(std::sqrt(6.0 / pi) * cp * s);
  w[2] = float(std::sqrt(3.0 / (2.0 * pi)) * (2.0 * ct - 1.0));
  w[3] = float(std::sqrt(6.0 / pi) * sp * s);
  if (terms <= 4) return;
  w[4] = float(std::sqrt(30.0 / pi) * (cp * cp - sp * sp) * (ct2 - ct));
  w[5] = float(std::sqrt(30.0 / pi) * cp * (2.0 * ct - 1.0) * s);
  w[6] = float(std::sqrt(5.0 / (2.0 * pi)) * (1.0 - 6.0 * ct + 6.0 * ct2));
  w[7] = float(std::sqrt(30.0 / pi) * sp * (2.0 * ct - 1.0) * s);
  w[8] = float(std::sqrt(30.0 / pi) * (2.0 * sp * cp) * (ct2 - ct));
}

// colour (3 channels) of one sample's coefficients `a` (and lrgb colour) for basis weights `w`
void evaluate_coefficients(RtiColor color, int n, const float* a, const float* lrgb, const float* w, float rgb[3]) {
  if (color == RtiColor::rgb) {
    for (int c = 0; c < 3; ++c) {
      float sum = 0;
      for (int t = 0; t < n; ++t) sum += a[c * n + t] * w[t];
      rgb[c] = sum;
    }
    return;
  }
  float lum = 0;
  for (int t = 0; t < n; ++t) lum += a[t] * w[t];
  if (color == RtiColor::lrgb) {
    for (int c = 0; c < 3; ++c) rgb[c] = lum * lrgb[c];
  } else {
    rgb[0] = rgb[1] = rgb[2] = lum;
  }
}

// colour (3 channels) of pixel `i` for precomputed basis weights
void evaluate_weights(const Rti& rti, std::size_t i, const float* w, float rgb[3]) {
  evaluate_coefficients(rti.color, rti.terms, rti.pixel(i), rti.color == RtiColor::lrgb ? &rti.rgb[i * 3] : nullptr, w,
                        rgb);
}

// the luminance function's coefficients (channel mean for rgb; lrgb's colour is a constant factor)
void luminance_terms(const Rti& rti, std::size_t i, float* out) {
  const float* a = rti.pixel(i);
  const int n = rti.terms;
  for (int t = 0; t < n; ++t)
    out[t] = rti.color == RtiColor::rgb ? (a[t] + a[n + t] + a[2 * n + t]) / 3.0f : a[t];
}

double ptm_value(const float* a, double u, double v) {
  return a[0] * u * u + a[1] * v * v + a[2] * u * v + a[3] * u + a[4] * v + a[5];
}

std::array<float, 3> ptm_normal(const float* a) {
  const double det = 4.0 * a[0] * a[1] - double(a[2]) * a[2];
  if (det > 1e-12 && a[0] < 0) {  // negative definite: the stationary point is the maximum
    const double u = (double(a[2]) * a[4] - 2.0 * a[1] * a[3]) / det;
    const double v = (double(a[2]) * a[3] - 2.0 * a[0] * a[4]) / det;
    const double r2 = u * u + v * v;
    if (r2 <= 1.0) return {float(u), float(v), float(std::sqrt(1.0 - r2))};
  }
  // on-circle fallback: the maximum over the disc lies on its rim (a grazing normal)
  int best = 0;
  double best_value = -1e300;
  constexpr int samples = 72;
  for (int k = 0; k < samples; ++k) {
    const double phi = 2.0 * pi * k / samples;
    const double value = ptm_value(a, std::cos(phi), std::sin(phi));
    if (value > best_value) best_value = value, best = k;
  }
  double lo = 2.0 * pi * (best - 1) / samples, hi = 2.0 * pi * (best + 1) / samples;
  for (int it = 0; it < 40; ++it) {  // golden-section search on the bracketing arc
    const double m1 = lo + (hi - lo) * 0.381966, m2 = lo + (hi - lo) * 0.618034;
    if (ptm_value(a, std::cos(m1), std::sin(m1)) < ptm_value(a, std::cos(m2), std::sin(m2)))
      lo = m1;
    else
      hi = m2;
  }
  const double phi = 0.5 * (lo + hi);
  return {float(std::cos(phi)), float(std::sin(phi)), 0.0f};
}

// HSH has no closed-form maximum: a grid over the disc of (lx, ly), then pattern-search refinement
struct HshSearch {
  static constexpr int grid = 15;
  std::vector<std::array<float, 2>> points;
  std::vector<float> weights;  // points.size() * terms
  int terms = 0;

  explicit HshSearch(int n) : terms(n) {
    for (int j = 0; j < grid; ++j)
      for (int i = 0; i < grid; ++i) {
        const float x = -1.0f + 2.0f * (i + 0.5f) / grid, y = -1.0f + 2.0f * (j + 0.5f) / grid;
        if (x * x + y * y > 0.995f) continue;
        points.push_back({x, y});
        float w[9];
        hsh_weights(n, x, y, std::sqrt(std::max(0.0f, 1.0f - x * x - y * y)), w);
        weights.insert(weights.end(), w, w + n);
      }
  }

  static double value(const float* lum, int n, double x, double y) {
    const double r2 = x * x + y * y;
    if (r2 > 1.0) return -1e300;
    float w[9];
    hsh_weights(n, x, y, std::sqrt(1.0 - r2), w);
    double s = 0;
    for (int t = 0; t < n; ++t) s += lum[t] * w[t];
    return s;
  }

  std::array<float, 3> normal(const float* lum) const {
    std::size_t best = 0;
    double best_value = -1e300;
    for (std::size_t k = 0; k < points.size(); ++k) {
      double s = 0;
      for (int t = 0; t < terms; ++t) s += lum[t] * weights[k * terms + t];
      if (s > best_value) best_value = s, best = k;
    }
    double x = points[best][0], y = points[best][1];
    double step = 1.0 / grid;
    for (int it = 0; it < 12; ++it) {
      bool moved = false;
      for (int d = 0; d < 8; ++d) {
        static const int dx[8] = {1, -1, 0, 0, 1, 1, -1, -1}, dy[8] = {0, 0, 1, -1, 1, -1, 1, -1};
        double nx = x + dx[d] * step, ny = y + dy[d] * step;
        const double r2 = nx * nx + ny * ny;
        if (r2 > 1.0) {  // keep the rim reachable: project back onto the circle
          const double r = std::sqrt(r2);
          nx /= r;
          ny /= r;
        }
        const double v = value(lum, terms, nx, ny);
        if (v > best_value) best_value = v, x = nx, y = ny, moved = true;
      }
      if (!moved) step *= 0.5;
    }
    const double z = std::sqrt(std::max(0.0, 1.0 - x * x - y * y));
    return {float(x), float(y), float(z)};
  }
};

std::array<float, 3> pixel_normal(const Rti& rti, std::size_t i, const HshSearch* search) {
  float lum[9];
  luminance_terms(rti, i, lum);
  if (rti.basis == RtiBasis::ptm) return ptm_normal(lum);
  if (search) return search->normal(lum);
  HshSearch local(rti.terms);
  return local.normal(lum);
}

float clamp01(float v) { return std::isfinite(v) ? std::min(1.0f, std::max(0.0f, v)) : 0.0f; }

// runs body(i) for every pixel on up to 8 threads (contiguous chunks); the first chunk reports
// progress, every chunk stops early on a cancel. body must not throw.
template <class F>
Status for_each_pixel(std::size_t pixels, Progress* progress, F&& body) {
  const std::size_t hardware = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t threads = std::min<std::size_t>({hardware, 8, pixels / 65536 + 1});
  const std::size_t chunk = (pixels + threads - 1) / threads;
  auto run = [&](std::size_t t) {
    const std::size_t begin = t * chunk, end = std::min(pixels, begin + chunk);
    for (std::size_t i = begin; i < end; ++i) {
      if ((i - begin) % 16384 == 0) {
        if (t == 0 && !Progress::step(progress, double(i - begin) / double(std::max<std::size_t>(1, end - begin))))
          return;
        if (Progress::cancelled(progress)) return;
      }
      body(i);
    }
  };
  std::vector<std::thread> workers;
  for (std::size_t t = 1; t < threads; ++t) workers.emplace_back(run, t);
  run(0);
  for (std::thread& w : workers) w.join();
  if (Progress::cancelled(progress)) return Status::cancelled();
  Progress::step(progress, 1.0);
  return {};
}

}  // namespace

void rti_weights(RtiBasis basis, int terms, const float light[3], float* weights) {
  double x, y, z;
  normalise_light(light, x, y, z);
  if (basis == RtiBasis::ptm) {
    weights[0] = float(x * x);
    weights[1] = float(y * y);
    weights[2] = float(x * y);
    weights[3] = float(x);
    weights[4] = float(y);
    weights[5] = 1.0f;
    return;
  }
  hsh_weights(terms, x, y, z, weights);
}

void rti_evaluate(const Rti& rti, std::size_t pixel, const float light[3], float rgb_out[3]) {
  float w[9];
  rti_weights(rti.basis, rti.terms, light, w);
  evaluate_weights(rti, pixel, w, rgb_out);
}

std::array<float, 3> rti_pixel_normal(const Rti& rti, std::size_t pixel) { return pixel_normal(rti, pixel, nullptr); }

RtiRelightSetup rti_relight_setup(RtiBasis basis, RtiColor color, int terms, const RelightParams& params) {
  RtiRelightSetup setup;
  setup.basis = basis;
  setup.color = color;
  setup.terms = terms;
  setup.params = params;
  rti_weights(basis, terms, params.light.data(), setup.weights);
  double lx, ly, lz;
  normalise_light(params.light.data(), lx, ly, lz);
  // specular: Blinn half vector between the light and the viewer (straight above the image)
  const double hz = lz + 1.0, hl = std::sqrt(lx * lx + ly * ly + hz * hz);
  setup.half[0] = float(lx / hl);
  setup.half[1] = float(ly / hl);
  setup.half[2] = float(hz / hl);
  return setup;
}

void rti_shade_sample(const RtiRelightSetup& setup, const float* a, const float* lrgb, const float n[3],
                      float rgb[3]) {
  const RelightParams& params = setup.params;
  if (params.mode == RelightMode::normals) {
    for (int c = 0; c < 3; ++c) rgb[c] = clamp01(0.5f * n[c] + 0.5f);
    return;
  }
  evaluate_coefficients(setup.color, setup.terms, a, lrgb, setup.weights, rgb);
  if (params.mode == RelightMode::specular_enhancement) {
    const double ndoth = std::max(0.0, double(n[0]) * setup.half[0] + double(n[1]) * setup.half[1] +
                                           double(n[2]) * setup.half[2]);
    const float spec = params.ks * float(std::pow(ndoth, double(params.exponent)));
    for (int c = 0; c < 3; ++c) rgb[c] = params.kd * rgb[c] + spec;
  } else if (params.mode == RelightMode::diffuse_gain) {
    float wn[9], peak[3];
    rti_weights(setup.basis, setup.terms, n, wn);
    evaluate_coefficients(setup.color, setup.terms, a, lrgb, wn, peak);
    for (int c = 0; c < 3; ++c) rgb[c] = peak[c] + params.gain * (rgb[c] - peak[c]);
  }
  for (int c = 0; c < 3; ++c) rgb[c] = clamp01(rgb[c]);
}

Status rti_relight(const Rti& rti, const RelightParams& params, std::vector<float>& rgba_out, Progress* progress) {
  STRATA_TRY(rti.validate());
  for (float v : params.light)
    if (!std::isfinite(v)) return Status::invalid("relight: the light direction must be finite");
  if (!std::isfinite(params.kd) || !std::isfinite(params.ks) || !(params.exponent >= 0.0f) ||
      !std::isfinite(params.exponent) || !(params.gain >= 0.0f) || !std::isfinite(params.gain))
    return Status::invalid("relight: kd, ks, exponent and gain must be finite (exponent and gain >= 0)");
  const std::size_t pixels = rti.pixel_count();
  rgba_out.assign(pixels * 4, 1.0f);
  const RtiRelightSetup setup = rti_relight_setup(rti.basis, rti.color, rti.terms, params);
  const bool needs_normal = params.mode != RelightMode::standard;
  const HshSearch* search = nullptr;
  std::unique_ptr<HshSearch> owned;
  if (needs_normal && rti.basis == RtiBasis::hsh) {
    owned = std::make_unique<HshSearch>(rti.terms);
    search = owned.get();
  }
  return for_each_pixel(pixels, progress, [&](std::size_t i) {
    const std::array<float, 3> n = needs_normal ? pixel_normal(rti, i, search) : std::array<float, 3>{0, 0, 1};
    rti_shade_sample(setup, rti.pixel(i), rti.color == RtiColor::lrgb ? &rti.rgb[i * 3] : nullptr, n.data(),
                     rgba_out.data() + i * 4);
  });
}

Status rti_normals_albedo(const Rti& rti, std::vector<float>& normals_out, std::vector<float>& albedo_out,
                          Progress* progress) {
  STRATA_TRY(rti.validate());
  const std::size_t pixels = rti.pixel_count();
  normals_out.resize(pixels * 3);
  albedo_out.resize(pixels * 3);
  std::unique_ptr<HshSearch> search;
  if (rti.basis == RtiBasis::hsh) search = std::make_unique<HshSearch>(rti.terms);
  return for_each_pixel(pixels, progress, [&](std::size_t i) {
    const std::array<float, 3> n = pixel_normal(rti, i, search.get());
    float rgb[3];
    rti_evaluate(rti, i, n.data(), rgb);
    for (int c = 0; c < 3; ++c) {
      normals_out[i * 3 + c] = n[c];
      albedo_out[i * 3 + c] = clamp01(rgb[c]);
    }
  });
}

}  // namespace strata

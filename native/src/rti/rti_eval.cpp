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
#include <vector>

#include "strata/rti.hpp"
#include "strata/workers.hpp"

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

// HSH has no closed-form maximum. The search: the luminance on a coarse grid of directions (the
// basis weights are computed once per grid direction, so the grid costs one small matrix-vector
// product per pixel), then Newton steps from the best grid direction with the exact gradient and
// Hessian, in a trust region, along the rim where the maximum lies there.
//
// The Newton steps see the basis in the disc coordinates (x, y) of the light, where it is smooth
// everywhere above the rim, the pole included (where the azimuth is undefined). With
// z = cos(theta) = sqrt(1 - x^2 - y^2), s = sqrt(z - z^2) (hsh_weights' s) and h = z / (1 + z):
// cos(phi) s = x sqrt(h), sin(phi) s = y sqrt(h), (cos^2 - sin^2)(phi) (z^2 - z) = -(x^2 - y^2) h
// and 2 sin(phi) cos(phi) (z^2 - z) = -2 x y h, so hsh_weights' terms become the expressions in
// hsh_luminance below (the tests check the normal is the maximum of rti_evaluate's luminance).

// a value with its gradient and Hessian in (x, y) (second-order forward differentiation)
struct Jet {
  double v = 0, x = 0, y = 0, xx = 0, xy = 0, yy = 0;
};

Jet operator+(Jet a, const Jet& b) {
  a.v += b.v, a.x += b.x, a.y += b.y, a.xx += b.xx, a.xy += b.xy, a.yy += b.yy;
  return a;
}

Jet operator*(double s, Jet a) {
  a.v *= s, a.x *= s, a.y *= s, a.xx *= s, a.xy *= s, a.yy *= s;
  return a;
}

Jet operator+(double s, Jet a) {
  a.v += s;
  return a;
}

Jet operator*(const Jet& a, const Jet& b) {
  return {a.v * b.v,
          a.x * b.v + a.v * b.x,
          a.y * b.v + a.v * b.y,
          a.xx * b.v + 2.0 * a.x * b.x + a.v * b.xx,
          a.xy * b.v + a.x * b.y + a.y * b.x + a.v * b.xy,
          a.yy * b.v + 2.0 * a.y * b.y + a.v * b.yy};
}

// f(a) for a function with value f and derivatives d1, d2 at a.v
Jet chain(const Jet& a, double f, double d1, double d2) {
  return {f,
          d1 * a.x,
          d1 * a.y,
          d2 * a.x * a.x + d1 * a.xx,
          d2 * a.x * a.y + d1 * a.xy,
          d2 * a.y * a.y + d1 * a.yy};
}

// the luminance sum_t lum[t] w_t(x, y) of an HSH with its gradient and Hessian; x^2 + y^2 < 1
Jet hsh_luminance(const float* lum, int terms, double x, double y) {
  const double c0 = 1.0 / std::sqrt(2.0 * pi), c1 = std::sqrt(6.0 / pi), c2 = std::sqrt(3.0 / (2.0 * pi));
  const double c4 = std::sqrt(30.0 / pi), c6 = std::sqrt(5.0 / (2.0 * pi));
  const Jet X{x, 1, 0, 0, 0, 0}, Y{y, 0, 1, 0, 0, 0};
  const double u = 1.0 - x * x - y * y, z = std::sqrt(u), q = 1.0 + z, h = z / q, g = std::sqrt(h);
  const Jet Z = chain(Jet{u, -2.0 * x, -2.0 * y, -2.0, 0.0, -2.0}, z, 0.5 / z, -0.25 / (u * z));
  const Jet H = chain(Z, h, 1.0 / (q * q), -2.0 / (q * q * q));
  const Jet G = chain(H, g, 0.5 / g, -0.25 / (h * g));
  const Jet Z2 = -1.0 + 2.0 * Z;  // 2 cos(theta) - 1
  Jet f = c0 * lum[0] + (c1 * G) * (double(lum[1]) * X + double(lum[3]) * Y) + (c2 * lum[2]) * Z2;
  if (terms <= 4) return f;
  f = f + (-c4 * H) * (double(lum[4]) * (X * X + -1.0 * (Y * Y)) + (2.0 * lum[8]) * (X * Y));
  f = f + (c4 * Z2 * G) * (double(lum[5]) * X + double(lum[7]) * Y);
  f = f + (c6 * lum[6]) * (1.0 + -6.0 * Z + 6.0 * (Z * Z));
  return f;
}

struct HshSearch {
  // rings of directions every 12 degrees of theta (and one on the rim), about 12 degrees apart
  static constexpr double spacing = 12.0 * pi / 180.0;
  static constexpr int most = 192;  // 177 used
  int terms = 0, count = 0;
  double rim = 0;  // hsh_weights keeps theta below 90 - 0.57 degrees: the disc's usable radius
  std::array<float, most> px{}, py{};
  std::vector<float> weights;  // term-major: weights[t * count + k] for direction k

  explicit HshSearch(int n) : terms(n), rim(std::cos(0.01)) {
    std::vector<float> w(std::size_t(most) * 9);
    for (int ring = 0; ring <= 8; ++ring) {
      const double theta = ring < 8 ? ring * spacing : 0.5 * pi - 0.01;
      const int around = std::max(1, int(std::ceil(2.0 * pi * std::sin(theta) / spacing)));
      for (int k = 0; k < around && count < most; ++k) {
        const double phi = 2.0 * pi * (k + 0.5 * (ring % 2)) / around;
        const double x = std::sin(theta) * std::cos(phi), y = std::sin(theta) * std::sin(phi);
        px[count] = float(x), py[count] = float(y);
        hsh_weights(n, x, y, std::cos(theta), &w[std::size_t(count) * 9]);
        ++count;
      }
    }
    weights.resize(std::size_t(terms) * count);
    for (int k = 0; k < count; ++k)
      for (int t = 0; t < terms; ++t) weights[std::size_t(t) * count + k] = w[std::size_t(k) * 9 + t];
  }

  std::array<float, 3> normal(const float* lum) const {
    std::array<float, most> score{};
    for (int t = 0; t < terms; ++t) {
      const float* w = &weights[std::size_t(t) * count];
      for (int k = 0; k < count; ++k) score[k] += lum[t] * w[k];
    }
    int best = 0;
    for (int k = 1; k < count; ++k)  // a branch (rarely taken), not max_element's chain of cmovs
      if (score[k] > score[best]) best = k;
    double x = px[best], y = py[best], trust = spacing;
    Jet f = hsh_luminance(lum, terms, x, y);
    // on the rim with the luminance still rising outwards
    auto on_rim = [&] { return x * x + y * y >= rim * rim * (1.0 - 1e-12) && x * f.x + y * f.y > 0.0; };
    for (int it = 0; it < 40 && trust > 1e-7; ++it) {
      double nx, ny, step;
      if (on_rim()) {  // the maximum is beyond the rim: Newton along it, in the azimuth
        const double d1 = -y * f.x + x * f.y;
        const double d2 = y * y * f.xx - 2.0 * x * y * f.xy + x * x * f.yy - (x * f.x + y * f.y);
        double dphi = d2 < 0.0 ? -d1 / d2 : (d1 > 0.0 ? trust : -trust) / rim;
        dphi = std::max(-trust / rim, std::min(trust / rim, dphi));
        const double c = std::cos(dphi), s = std::sin(dphi);
        nx = x * c - y * s, ny = x * s + y * c, step = std::fabs(dphi) * rim;
      } else {
        const double det = f.xx * f.yy - f.xy * f.xy;
        double dx, dy;
        if (f.xx < 0.0 && det > 0.0) {  // concave here: the Newton step
          dx = (f.xy * f.y - f.yy * f.x) / det;
          dy = (f.xy * f.x - f.xx * f.y) / det;
        } else {  // not concave: uphill by the trust radius
          const double gn = std::sqrt(f.x * f.x + f.y * f.y);
          if (!(gn > 0.0)) break;
          dx = f.x / gn * trust, dy = f.y / gn * trust;
        }
        step = std::sqrt(dx * dx + dy * dy);
        if (!std::isfinite(step)) break;
        if (step > trust) dx *= trust / step, dy *= trust / step, step = trust;
        nx = x + dx, ny = y + dy;
        const double r = std::sqrt(nx * nx + ny * ny);
        if (r > rim) nx *= rim / r, ny *= rim / r;
      }
      const Jet g = hsh_luminance(lum, terms, nx, ny);
      if (g.v >= f.v) {
        x = nx, y = ny, f = g;
        if (step < 1e-7) break;
        if (step >= trust) trust = std::min(2.0 * trust, 2.0 * spacing);  // a full step: widen
      } else {
        trust = 0.25 * step;
      }
    }
    if (on_rim()) {  // a grazing normal, as the PTM's on-circle fallback
      const double r = std::sqrt(x * x + y * y);
      return {float(x / r), float(y / r), 0.0f};
    }
    return {float(x), float(y), float(std::sqrt(std::max(0.0, 1.0 - x * x - y * y)))};
  }
};

// one search per HSH order, made once
const HshSearch& hsh_search(int terms) {
  static const HshSearch second(4), third(9);
  return terms <= 4 ? second : third;
}

std::array<float, 3> pixel_normal(const Rti& rti, std::size_t i, const HshSearch* search) {
  float lum[9];
  luminance_terms(rti, i, lum);
  if (rti.basis == RtiBasis::ptm) return ptm_normal(lum);
  return (search ? *search : hsh_search(rti.terms)).normal(lum);
}

float clamp01(float v) { return std::isfinite(v) ? std::min(1.0f, std::max(0.0f, v)) : 0.0f; }

// runs body(i) for every pixel, in runs of pixels over the core's workers; stops early on a
// cancel. body must not throw (pixel maths only).
template <class F>
Status for_each_pixel(std::size_t pixels, Progress* progress, F&& body) {
  constexpr std::size_t run = 65536;
  STRATA_TRY(parallel_for(
      "evaluating the RTI", (pixels + run - 1) / run, 0,
      [&](std::size_t r, int) -> Status {
        const std::size_t begin = r * run, end = std::min(pixels, begin + run);
        for (std::size_t i = begin; i < end; ++i) body(i);
        return {};
      },
      progress, 0.0, 1.0));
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

// RTI relighting of a fragment: bilinear coefficients at the fragment's uv, the RTI's colour for
// the light (weights computed once per render in RtiView::setup) and the viewing mode.
// Keep in sync with strata_rti_layer_color in shaders/strata_rti_lib.glsl.
#include "rti_shade.hpp"

#include <cmath>

namespace strata {
namespace {

// floor without a libm call; |f| < 2^31
inline int floor_int(float f) {
  const int i = static_cast<int>(f);
  return f < float(i) ? i - 1 : i;
}

inline int clamp_index(int i, int n) { return i < 0 ? 0 : (i >= n ? n - 1 : i); }

// the texel vector at uv: bilinear, texel centres at (i + 0.5) / size, v = 0 at the bottom row
// (as sample() in material.cpp), but clamped to the edge: an RTI does not tile, and wrapping would
// blend the opposite border into the outermost half texel
void sample_texel(const RtiView& rti, const float uv[2], int floats, float* out) {
  float fx = uv[0] * float(rti.width) - 0.5f, fy = uv[1] * float(rti.height) - 0.5f;
  if (!(std::fabs(fx) < 1e7f)) fx = 0;  // NaN or absurd uv: any texel, never out of bounds
  if (!(std::fabs(fy) < 1e7f)) fy = 0;
  const int ix = floor_int(fx), iy = floor_int(fy);
  const float ax = fx - float(ix), ay = fy - float(iy);
  const int x0 = clamp_index(ix, rti.width), y0 = clamp_index(iy, rti.height);
  const int x1 = clamp_index(ix + 1, rti.width), y1 = clamp_index(iy + 1, rti.height);
  const std::size_t w = std::size_t(rti.width);
  const std::size_t i00 = (y0 * w + x0) * 4, i10 = (y0 * w + x1) * 4, i01 = (y1 * w + x0) * 4, i11 = (y1 * w + x1) * 4;
  for (int k = 0; k < floats; ++k) {
    const float* p = rti.planes[k / 3] + k % 3;
    const float bottom = p[i00] + ax * (p[i10] - p[i00]);
    const float top = p[i01] + ax * (p[i11] - p[i01]);
    out[k] = bottom + ay * (top - bottom);
  }
}

}  // namespace

bool rti_shade_fragment(const RtiView& rti, ShadingMode mode, const float uv[2], shading::Vec3& linear_color_out) {
  if (rti.empty() || mode == ShadingMode::geometry) return false;
  const RtiRelightSetup& setup = rti.setup;
  const int floats = rti_texel_floats(setup.color, setup.terms);
  float texel[max_rti_planes * 3];
  sample_texel(rti, uv, floats, texel);
  float* n = texel + floats - 3;
  const float len2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
  if (!(len2 > 0.25f)) return false;  // the RTI does not see this texel (or only its edge)
  const float inv = 1.0f / std::sqrt(len2);
  for (int c = 0; c < 3; ++c) n[c] *= inv;
  const int stride = setup.color == RtiColor::rgb ? 3 * setup.terms : setup.terms;
  float rgb[3];
  rti_shade_sample(setup, texel, texel + stride, n, rgb);
  linear_color_out = {shading::srgb_to_linear(rgb[0]), shading::srgb_to_linear(rgb[1]),
                      shading::srgb_to_linear(rgb[2])};
  return true;
}

Status check_rti_view(const RtiView& rti, const std::string& what) {
  if (rti.empty()) return {};
  const std::string name = what + " rti";
  const RtiRelightSetup& s = rti.setup;
  const bool terms_ok = s.basis == RtiBasis::ptm ? s.terms == 6 : (s.terms == 4 || s.terms == 9);
  if (!terms_ok)
    return Status::invalid(name + ": " + std::to_string(s.terms) + " terms do not fit its basis (PTM: 6, HSH: 4 or 9)");
  const int planes = rti_coefficient_planes(s.color, s.terms);
  if (rti.plane_count != planes)
    return Status::invalid(name + ": has " + std::to_string(rti.plane_count) + " coefficient planes; this kind of RTI needs " +
                           std::to_string(planes));
  STRATA_TRY(check_image_size(rti.width, rti.height, name + " coefficient maps"));
  for (int p = 0; p < planes; ++p)
    if (!rti.planes[p]) return Status::invalid(name + ": coefficient plane " + std::to_string(p) + " is missing");
  const RelightParams& params = s.params;
  for (float v : params.light)
    if (!std::isfinite(v)) return Status::invalid(name + ": the light direction must be finite");
  if (!std::isfinite(params.kd) || !std::isfinite(params.ks) || !(params.exponent >= 0.0f) ||
      !std::isfinite(params.exponent) || !(params.gain >= 0.0f) || !std::isfinite(params.gain))
    return Status::invalid(name + ": kd, ks, exponent and gain must be finite (exponent and gain >= 0)");
  const RtiRelightSetup fresh = rti_relight_setup(s.basis, s.color, s.terms, params);
  for (int t = 0; t < s.terms; ++t)
    if (fresh.weights[t] != s.weights[t])
      return Status::invalid(name + ": its weights are not the light's (fill setup with rti_relight_setup)");
  return {};
}

}  // namespace strata

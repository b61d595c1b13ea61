// The resolve of the layer view (ARCHITECTURE.md §4, Rule weights): the present layers of a
// pixel, weighted by d / v_alpha and renormalized so the weights present sum to 1, composited
// in linear rgb and encoded to sRGB. Both render paths end here.
#include <cmath>

#include "render_internal.hpp"

namespace strata {

float layer_weight(bool highlighted, std::size_t d, std::size_t k, float v_alpha) {
  if (k == 0) return 0.0f;
  if (d == 0 || d >= k) return 1.0f / float(k);  // nothing (or everything) highlighted: equal weights
  return highlighted ? v_alpha / float(d) : (1.0f - v_alpha) / float(k - d);
}

namespace render_internal {

namespace {

// sRGB encoding through a table (pow per channel would cost more than the shading): linear
// interpolation on a square-root spaced grid keeps the error below 2e-5, far below 1/255
struct SrgbEncodeTable {
  static constexpr int size = 4096;
  float values[size + 1];
  SrgbEncodeTable() {
    for (int i = 0; i <= size; ++i) {
      const float s = float(i) / size;
      values[i] = shading::linear_to_srgb(s * s);
    }
  }
  float operator()(float c) const {
    if (!(c > 0.0f)) return 0.0f;  // also NaN: a bad texel must not become a NaN pixel
    if (c >= 1.0f) return 1.0f;
    const float f = std::sqrt(c) * size;
    const int i = static_cast<int>(f);
    return values[i] + (f - float(i)) * (values[i + 1] - values[i]);
  }
};

const SrgbEncodeTable& encode_table() {
  static const SrgbEncodeTable table;
  return table;
}

}  // namespace

void write_pixel(shading::Vec3 c, float alpha, float* rgba) {
  const SrgbEncodeTable& encode = encode_table();
  rgba[0] = encode(c.x);
  rgba[1] = encode(c.y);
  rgba[2] = encode(c.z);
  rgba[3] = alpha;
}

void resolve_pixel(const Scene& scene, uint64_t present, const Hit* hits, float* rgba) {
  float weight_sum = 0.0f;
  for (uint64_t bits = present; bits; bits &= bits - 1)
    weight_sum += scene.layers[static_cast<std::size_t>(__builtin_ctzll(bits))].weight;
  if (!(weight_sum > 0.0f)) {  // no layer present, or only layers of weight 0 (v_alpha = 1)
    rgba[0] = rgba[1] = rgba[2] = rgba[3] = 0.0f;
    return;
  }
  shading::Vec3 sum;
  for (uint64_t bits = present; bits; bits &= bits - 1) {
    const std::size_t layer = static_cast<std::size_t>(__builtin_ctzll(bits));
    const float w = scene.layers[layer].weight;
    if (w <= 0.0f) continue;  // weight 0: not shaded at all
    sum = sum + shade_fragment(scene, layer, hits[layer], true) * w;
  }
  write_pixel(sum * (1.0f / weight_sum), 1.0f, rgba);
}

}  // namespace render_internal
}  // namespace strata

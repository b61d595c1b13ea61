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

void resolve_tile(const Scene& scene, const TileTarget& r, TileScratch& scratch, RenderResult& out) {
  const std::size_t n = std::size_t(r.w) * r.h;
  scratch.accum.assign(n * 3, 0.0f);
  scratch.weight_sum.assign(n, 0.0f);
  scratch.requests.resize(n);
  scratch.colors.resize(n);
  float* accum = scratch.accum.data();
  float* weight_sum = scratch.weight_sum.data();
  // layer by layer in ascending order, so every pixel sums its layers in the same order
  for (std::size_t l = 0; l < scene.layers.size(); ++l) {
    const float w = scene.layers[l].weight;
    if (w <= 0.0f) continue;  // weight 0 (v_alpha = 1, not highlighted): not shaded at all
    const uint8_t* present = scratch.front.data() + l * n;
    const Hit* hits = scratch.hits.data() + l * n;
    std::size_t count = 0;
    for (std::size_t p = 0; p < n; ++p)
      if (present[p]) scratch.requests[count++] = ShadeRequest{hits[p].tri, hits[p].b1, hits[p].b2, uint32_t(p), true};
    shade_fragments(scene, l, scratch.requests.data(), count, scratch.colors.data());
    for (std::size_t i = 0; i < count; ++i) {
      const std::size_t p = scratch.requests[i].pixel;
      const shading::Vec3 c = scratch.colors[i];
      accum[p * 3] += c.x * w;
      accum[p * 3 + 1] += c.y * w;
      accum[p * 3 + 2] += c.z * w;
      weight_sum[p] += w;
    }
  }
  for (int y = 0; y < r.h; ++y)
    for (int x = 0; x < r.w; ++x) {
      const std::size_t p = std::size_t(y) * r.w + x;
      float* rgba = out.rgba.data() + (std::size_t(r.y0 + y) * scene.width + (r.x0 + x)) * 4;
      if (!(weight_sum[p] > 0.0f)) {  // no layer present, or only layers of weight 0
        rgba[0] = rgba[1] = rgba[2] = rgba[3] = 0.0f;
        continue;
      }
      const float inv = 1.0f / weight_sum[p];
      write_pixel(shading::Vec3{accum[p * 3] * inv, accum[p * 3 + 1] * inv, accum[p * 3 + 2] * inv}, 1.0f, rgba);
    }
}

}  // namespace render_internal
}  // namespace strata

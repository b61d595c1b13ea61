// Height field -> tangent-space normal map by central differences.
#include "strata/height_to_normal.hpp"

#include <cmath>

#include "strata/image.hpp"

namespace strata {

Status height_to_normal(const float* height, int width, int height_px, double texel_size_u, double texel_size_v,
                        double strength, std::vector<float>& rgba_out) {
  STRATA_TRY(check_image_size(width, height_px, "height map"));
  if (!height) return Status::invalid("height map: no values");
  if (!(texel_size_u > 0.0) || !(texel_size_v > 0.0) || !std::isfinite(texel_size_u) || !std::isfinite(texel_size_v))
    return Status::invalid("height map: texel size must be a positive number");
  if (!std::isfinite(strength)) return Status::invalid("height map: strength must be finite");
  rgba_out.assign(static_cast<std::size_t>(width) * height_px * 4, 1.0f);
  auto at = [&](int x, int y) {
    x = x < 0 ? 0 : (x >= width ? width - 1 : x);
    y = y < 0 ? 0 : (y >= height_px ? height_px - 1 : y);
    const float h = height[static_cast<std::size_t>(y) * width + x];
    return std::isfinite(h) ? double(h) : 0.0;  // a missing sample reads as flat
  };
  for (int y = 0; y < height_px; ++y) {
    for (int x = 0; x < width; ++x) {
      // one-sided at the borders: the clamped neighbour is the texel itself
      const int x0 = x > 0 ? x - 1 : x, x1 = x + 1 < width ? x + 1 : x;
      const int y0 = y > 0 ? y - 1 : y, y1 = y + 1 < height_px ? y + 1 : y;
      const double du = (x1 - x0) * texel_size_u, dv = (y1 - y0) * texel_size_v;
      const double dhdu = du > 0 ? (at(x1, y) - at(x0, y)) / du : 0.0;
      const double dhdv = dv > 0 ? (at(x, y1) - at(x, y0)) / dv : 0.0;
      double n[3] = {-strength * dhdu, -strength * dhdv, 1.0};
      const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      float* out = rgba_out.data() + (static_cast<std::size_t>(y) * width + x) * 4;
      for (int a = 0; a < 3; ++a) out[a] = static_cast<float>(0.5 * (n[a] / len) + 0.5);
    }
  }
  return {};
}

Status height_image_to_normal(const float* rgba, int width, int height_px, double size_u, double size_v,
                              double height_scale, double strength, std::vector<float>& rgba_out) {
  STRATA_TRY(check_image_size(width, height_px, "height map"));
  if (!(size_u > 0.0) || !(size_v > 0.0) || !(height_scale > 0.0) || !std::isfinite(size_u) ||
      !std::isfinite(size_v) || !std::isfinite(height_scale))
    return Status::invalid("height map: size_u, size_v and height_scale must be positive numbers");
  std::vector<float> heights(static_cast<std::size_t>(width) * static_cast<std::size_t>(height_px));
  for (std::size_t i = 0; i < heights.size(); ++i) heights[i] = static_cast<float>(rgba[4 * i] * height_scale);
  return height_to_normal(heights.data(), width, height_px, size_u / width, size_v / height_px, strength, rgba_out);
}

}  // namespace strata

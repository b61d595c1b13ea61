// Strata core: images as Blender holds them, borrowed without copying.
//
// Image.pixels gives float32 RGBA, 4 values per pixel, rows from the *bottom* of the image up
// (row 0 = v in [0, 1/height)), values in the image's own colour space: for an sRGB byte image
// they are the stored bytes / 255 (not linearized). `srgb` says whether the values are sRGB
// encoded (base colour) or linear data (normal, roughness, metallic, occlusion maps).
//
// An 8-bit image may instead be given as its bytes (RGBA, same order): byte b stands for the
// float b * (1 / 255), exactly what Image.pixels gives for it, so a byte view and Blender's float
// pixels of the same image render and export to the same bits, at a quarter of the memory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "strata/limits.hpp"
#include "strata/status.hpp"

namespace strata {

struct ImageView {
  const float* rgba = nullptr;  // width * height * 4 floats, bottom row first; null = no image
  int width = 0;
  int height = 0;
  bool srgb = true;
  const uint8_t* bytes = nullptr;  // or width * height * 4 bytes (then rgba is null)

  bool empty() const { return (!rgba && !bytes) || width <= 0 || height <= 0; }
  std::size_t pixel_count() const { return static_cast<std::size_t>(width) * static_cast<std::size_t>(height); }
};

// the float Image.pixels holds for byte b of an 8-bit image (Blender: b * (1.0f / 255.0f))
inline float byte_to_float(uint8_t b) { return float(b) * (1.0f / 255.0f); }

// an owned 8-bit RGBA image, bottom row first like ImageView (writers flip to top-first)
struct ImageRGBA8 {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;  // width * height * 4

  std::size_t pixel_count_bytes() const { return static_cast<std::size_t>(width) * height * 4; }

  uint8_t* texel(int x, int y) { return pixels.data() + (static_cast<std::size_t>(y) * width + x) * 4; }
  const uint8_t* texel(int x, int y) const {
    return pixels.data() + (static_cast<std::size_t>(y) * width + x) * 4;
  }
};


// refuses sizes <= 0 or beyond the limits with a message naming `what` and the memory needed
Status check_image_size(int width, int height, const std::string& what);

}  // namespace strata

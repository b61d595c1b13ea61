// Image size limits shared by every image-producing entry point.
#include "strata/image.hpp"

#include <cstdio>

namespace strata {

Status check_image_size(int width, int height, const std::string& what) {
  if (width <= 0 || height <= 0)
    return Status::invalid(what + ": size " + std::to_string(width) + " x " + std::to_string(height) +
                           " is empty; both sides must be at least 1 pixel");
  const std::size_t pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  if (width > max_image_side || height > max_image_side || pixels > max_image_pixels) {
    char gib[32];
    std::snprintf(gib, sizeof gib, "%.1f", double(pixels) * 4.0 / (1024.0 * 1024.0 * 1024.0));
    return Status::memory(what + ": " + std::to_string(width) + " x " + std::to_string(height) +
                          " pixels would need " + gib + " GiB at 8 bits per channel; the limit is " +
                          std::to_string(max_image_side) + " pixels a side and " +
                          std::to_string(max_image_pixels >> 20) + " Mpixels");
  }
  return {};
}

}  // namespace strata

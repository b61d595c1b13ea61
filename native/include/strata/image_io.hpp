// Strata core: reading and writing image files through OpenImageIO.
//
// Pixels in memory are RGBA, bottom row first (as Blender stores them); files are written top
// row first as every viewer expects. Sizes are checked (check_image_size) before any pixel
// memory is allocated, so a corrupt header cannot ask for gigabytes.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "strata/image.hpp"
#include "strata/status.hpp"

namespace strata {

struct ImageFile {
  int width = 0, height = 0;
  int channels = 0;           // channels in the file (1, 2, 3 or 4)
  int bits_per_channel = 0;   // 8, 16, 32 ...
  bool is_float = false;      // half/float pixels in the file
  std::string color_space;    // OpenImageIO's "oiio:ColorSpace" (e.g. "sRGB", "Linear"), may be empty
  std::string format_name;    // "png", "jpeg", "openexr", ...
  std::vector<float> rgba;    // width * height * 4, bottom row first, values as stored (not linearized)
};

// reads the header only (size, channels, bits); no pixel memory
Status read_image_info(const std::string& path, ImageFile& out);
// reads the whole image as float RGBA (grey -> rgb, missing alpha = 1)
Status read_image(const std::string& path, ImageFile& out);
// reads an image of 8 bits a channel as its bytes, RGBA bottom row first (grey -> rgb, missing
// alpha = 255): the bytes Blender holds for the same file. `out` has room for the size that
// `header` (read_image_info's) says; a file that is not 8-bit, or no longer matches the header,
// is refused by name.
Status read_image_rgba8(const std::string& path, const ImageFile& header, uint8_t* out);

// `format` is a file extension without the dot ("png", "exr", "jpg"); empty: from the path.
// The file is written exactly at `path` (callers that need all-or-nothing output write to a
// temporary name and rename; see print export).
// 8-bit RGBA: PNG keeps the bytes exactly (alpha straight, as colour printers read it).
Status write_image_rgba8(const std::string& path, const ImageRGBA8& image, const std::string& format = "");
// 8-bit RGBA PNG with a zlib level (0..9; 1 is fast and what the print export uses)
Status write_png_rgba8(const std::string& path, const ImageRGBA8& image, int compression_level);
// float RGBA: PNG quantises to 8 bits (values clamped to [0, 1], rounded); EXR keeps half floats
Status write_image_float(const std::string& path, const float* rgba, int width, int height,
                         const std::string& format = "");

// makes OpenImageIO's per-thread error string on the calling thread (see prepare_thread in
// strata/workers.hpp: a thread-local first touched when memory has run out aborts the process)
void prepare_image_io_thread() noexcept;

}  // namespace strata

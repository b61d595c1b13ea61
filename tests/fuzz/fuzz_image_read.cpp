// libFuzzer target: read_image_info + read_image + read_image_rgba8 (OpenImageIO through
// strata/image_io.hpp; the byte read checked against the float read) on
// arbitrary bytes saved under a PNG, JPEG, EXR, TIFF, TGA, BMP or HDR name. The first byte picks
// the extension; OpenImageIO also sniffs the content, so corrupt files of every kind are reached.
#include <OpenImageIO/imageio.h>

#include <cmath>

#include "fuzz_common.hpp"
#include "strata/image_io.hpp"

namespace {
const char* const extensions[] = {".png", ".jpg", ".exr", ".tif", ".tga", ".bmp", ".hdr", ".jpeg"};
}

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  OIIO::attribute("threads", 1);  // one thread: reproducible and fair to the other fuzzers
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  static strata_fuzz::TempFile files[8] = {
      strata_fuzz::TempFile(extensions[0]), strata_fuzz::TempFile(extensions[1]), strata_fuzz::TempFile(extensions[2]),
      strata_fuzz::TempFile(extensions[3]), strata_fuzz::TempFile(extensions[4]), strata_fuzz::TempFile(extensions[5]),
      strata_fuzz::TempFile(extensions[6]), strata_fuzz::TempFile(extensions[7])};
  strata_fuzz::TempFile& file = files[data[0] & 7];
  const std::string& path = file.write(data + 1, size - 1);
  strata::ImageFile info;
  const strata::Status header = strata::read_image_info(path, info);
  // A few hundred bytes can declare a 12,000 x 15,000 JPEG: decoding it (3 GB as float RGBA)
  // takes the sanitized decoder past the timeout and tests only its speed. Headers of any size
  // are still read; the size limits themselves are the bad-input matrix's (docs/hardening.md).
  if (header.ok() && std::size_t(info.width) * std::size_t(info.height) > (std::size_t(1) << 22)) return 0;
  strata::ImageFile image;
  const strata::Status status = strata::read_image(path, image);
  if (status.ok()) {
    if (image.width <= 0 || image.height <= 0) __builtin_trap();
    if (image.rgba.size() != std::size_t(image.width) * image.height * 4) __builtin_trap();
    if (!header.ok()) __builtin_trap();  // a readable image has a readable header
    if (!image.is_float && image.bits_per_channel == 8) {
      // the byte read of an 8-bit file: the float read's values x 255 (within 1: a reader may
      // widen 5- or 6-bit fields straight to float), or a clean refusal
      std::vector<uint8_t> bytes(image.rgba.size());
      if (strata::read_image_rgba8(path, info, bytes.data()).ok())
        for (std::size_t i = 0; i < bytes.size(); ++i)
          if (std::fabs(float(bytes[i]) - image.rgba[i] * 255.0f) > 1.0f) __builtin_trap();
    }
  }
  return 0;
}

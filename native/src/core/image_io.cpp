// Image files through OpenImageIO: the only place Strata touches image file formats.
#include "strata/image_io.hpp"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>

namespace strata {
namespace {


std::string extension_of(const std::string& path) {
  const std::size_t slash = path.find_last_of("/\\");
  const std::size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

Status open_input(const std::string& path, std::unique_ptr<OIIO::ImageInput>& in, ImageFile& out) {
  // straight alpha as stored: a (255,255,255,0) texel must stay white, not become black
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  in = OIIO::ImageInput::open(path, &config);
  if (!in) {
    std::string why = OIIO::geterror();
    if (why.empty()) why = "unknown format or unreadable file";
    return Status::io("cannot read image '" + path + "': " + why);
  }
  const OIIO::ImageSpec& spec = in->spec();
  out.width = spec.width;
  out.height = spec.height;
  out.channels = spec.nchannels;
  out.bits_per_channel = static_cast<int>(spec.format.size() * 8);
  out.is_float = spec.format.is_floating_point();
  out.color_space = spec.get_string_attribute("oiio:ColorSpace");
  out.format_name = in->format_name();
  if (out.channels < 1) return Status::io("image '" + path + "' has no channels");
  return check_image_size(out.width, out.height, "image '" + path + "'");
}

std::unique_ptr<OIIO::ImageOutput> create_output(const std::string& path, const std::string& format,
                                                 Status& status) {
  const std::string ext = format.empty() ? extension_of(path) : format;
  auto out = OIIO::ImageOutput::create(ext.empty() ? path : "x." + ext);
  if (!out) status = Status::io("cannot write image '" + path + "': no writer for format '" + ext + "'");
  return out;
}

// a PNG at zlib `level` with libpng's "up" filter: its adaptive filter choice takes about twice
// as long for the same pixels, in a file of about the same size here
void set_png_speed(OIIO::ImageSpec& spec, int level) {
  spec.attribute("compression", "zip:" + std::to_string(level));
  spec.attribute("png:compressionLevel", level);
  spec.attribute("png:filter", 32);  // PNG_FILTER_UP
}

// the rows of `image` (bottom row first in memory) top row first, one scanline call each: the
// pixels are already the file's format, so OpenImageIO passes each row straight on. (Given the
// whole image with a negative row stride, OpenImageIO 3 first copies it into a buffer of its
// own, and its page faults made a 4096² PNG 2.5 times slower than with OpenImageIO 2.4.)
bool write_rows_top_down(OIIO::ImageOutput& out, const ImageRGBA8& image) {
  const std::size_t row = static_cast<std::size_t>(image.width) * 4;
  for (int y = 0; y < image.height; ++y) {
    const uint8_t* pixels = image.pixels.data() + static_cast<std::size_t>(image.height - 1 - y) * row;
    if (!out.write_scanline(y, 0, OIIO::TypeDesc::UINT8, pixels)) return false;
  }
  return true;
}

Status finish(OIIO::ImageOutput& out, const std::string& path, bool wrote) {
  const bool closed = out.close();
  if (!wrote || !closed) {
    std::string why = out.geterror();
    if (why.empty()) why = "write failed (disk full or folder not writable?)";
    return Status::io("cannot write image '" + path + "': " + why);
  }
  return {};
}

}  // namespace

Status read_image_info(const std::string& path, ImageFile& out) {
  out = ImageFile{};
  std::unique_ptr<OIIO::ImageInput> in;
  return open_input(path, in, out);
}

namespace {

// the file's pixels as T (top row first, its own channels) -> RGBA bottom row first at `rgba`,
// grey spread to rgb, alpha `opaque` where the file has none
template <typename T>
Status read_rgba(OIIO::ImageInput& in, const std::string& path, const ImageFile& info, OIIO::TypeDesc type, T opaque,
                 T* rgba) {
  const int w = info.width, h = info.height, nc = info.channels;
  const OIIO::stride_t row = static_cast<OIIO::stride_t>(w) * 4 * sizeof(T);
  T* top = rgba + static_cast<std::size_t>(h - 1) * w * 4;
  std::vector<T> file_pixels;  // files of other than 4 channels, before they are spread to RGBA
  if (nc != 4) file_pixels.resize(static_cast<std::size_t>(w) * h * nc);
  // RGBA straight into place, bottom row first: the top row last, by a negative row stride
  const bool read = nc == 4 ? in.read_image(0, 0, 0, 4, type, top, 4 * sizeof(T), -row)
                            : in.read_image(0, 0, 0, nc, type, file_pixels.data());
  if (!read) {
    std::string why = in.geterror();
    return Status::io("cannot read image '" + path + "': " + (why.empty() ? "truncated or corrupt data" : why));
  }
  // some readers (libjpeg: "Premature end of JPEG file") fill the missing part with grey and
  // only leave a message: a truncated file must not become a silently wrong texture
  const std::string warning = in.geterror();
  if (!warning.empty()) return Status::io("cannot read image '" + path + "': truncated or corrupt (" + warning + ")");
  if (nc == 4) return {};
  for (int y = 0; y < h; ++y) {
    const T* src_row = file_pixels.data() + static_cast<std::size_t>(h - 1 - y) * w * nc;  // file is top first
    T* dst_row = rgba + static_cast<std::size_t>(y) * w * 4;
    for (int x = 0; x < w; ++x) {
      const T* s = src_row + static_cast<std::size_t>(x) * nc;
      T* d = dst_row + static_cast<std::size_t>(x) * 4;
      if (nc <= 2) {
        d[0] = d[1] = d[2] = s[0];
        d[3] = nc == 2 ? s[1] : opaque;
      } else {
        d[0] = s[0];
        d[1] = s[1];
        d[2] = s[2];
        d[3] = nc >= 4 ? s[3] : opaque;
      }
    }
  }
  return {};
}

}  // namespace

Status read_image(const std::string& path, ImageFile& out) {
  out = ImageFile{};
  std::unique_ptr<OIIO::ImageInput> in;
  STRATA_TRY(open_input(path, in, out));
  out.rgba.resize(static_cast<std::size_t>(out.width) * out.height * 4);
  return read_rgba(*in, path, out, OIIO::TypeDesc::FLOAT, 1.0f, out.rgba.data());
}

Status read_image_rgba8(const std::string& path, const ImageFile& header, uint8_t* out) {
  ImageFile now;
  std::unique_ptr<OIIO::ImageInput> in;
  STRATA_TRY(open_input(path, in, now));
  if (now.is_float || now.bits_per_channel != 8)
    return Status::invalid("image '" + path + "' has " + std::to_string(now.bits_per_channel) + "-bit" +
                           (now.is_float ? " float" : "") + " channels, not 8-bit ones");
  if (now.width != header.width || now.height != header.height || now.channels != header.channels)
    return Status::io("image '" + path + "' changed while it was read");
  return read_rgba(*in, path, now, OIIO::TypeDesc::UINT8, uint8_t(255), out);
}

Status write_image_rgba8(const std::string& path, const ImageRGBA8& image, const std::string& format) {
  STRATA_TRY(check_image_size(image.width, image.height, "image '" + path + "'"));
  if (image.pixels.size() != image.pixel_count_bytes())
    return Status::invalid("image '" + path + "': pixel buffer does not match its size");
  Status status;
  auto out = create_output(path, format, status);
  if (!out) return status;
  OIIO::ImageSpec spec(image.width, image.height, 4, OIIO::TypeDesc::UINT8);
  spec.attribute("oiio:ColorSpace", "sRGB");
  spec.attribute("oiio:UnassociatedAlpha", 1);  // our alpha is straight: write the bytes unchanged
  if (!out->open(path, spec)) return finish(*out, path, false);
  return finish(*out, path, write_rows_top_down(*out, image));
}

Status write_png_rgba8(const std::string& path, const ImageRGBA8& image, int compression_level) {
  STRATA_TRY(check_image_size(image.width, image.height, "image '" + path + "'"));
  if (image.pixels.size() != image.pixel_count_bytes())
    return Status::invalid("image '" + path + "': pixel buffer does not match its size");
  const int level = std::clamp(compression_level, 0, 9);
  Status status;
  auto out = create_output(path, "png", status);
  if (!out) return status;
  OIIO::ImageSpec spec(image.width, image.height, 4, OIIO::TypeDesc::UINT8);
  spec.attribute("oiio:ColorSpace", "sRGB");
  spec.attribute("oiio:UnassociatedAlpha", 1);
  set_png_speed(spec, level);
  if (!out->open(path, spec)) return finish(*out, path, false);
  return finish(*out, path, write_rows_top_down(*out, image));
}

Status write_image_float(const std::string& path, const float* rgba, int width, int height,
                         const std::string& format) {
  STRATA_TRY(check_image_size(width, height, "image '" + path + "'"));
  if (!rgba) return Status::invalid("image '" + path + "': no pixels");
  Status status;
  auto out = create_output(path, format, status);
  if (!out) return status;
  const std::string ext = format.empty() ? extension_of(path) : format;
  const bool keep_float = ext == "exr" || ext == "hdr" || ext == "tif" || ext == "tiff";
  OIIO::ImageSpec spec(width, height, 4, keep_float ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::UINT8);
  spec.attribute("oiio:UnassociatedAlpha", 1);
  // zlib level 1, as the print export's PNGs: the default level 6 takes longer for the same
  // pixels in a smaller file (352 KB at level 1 for the render benchmark's 1024 x 1024 view), and
  // Render Layer View waits for this writer
  if (ext == "png") set_png_speed(spec, 1);
  if (!out->open(path, spec)) return finish(*out, path, false);
  const std::size_t n = static_cast<std::size_t>(width) * height * 4;
  std::vector<float> clean(rgba, rgba + n);
  for (float& v : clean) {
    if (!std::isfinite(v)) v = 0.0f;
    if (!keep_float) v = std::clamp(v, 0.0f, 1.0f);
  }
  const OIIO::stride_t row = static_cast<OIIO::stride_t>(width) * 4 * sizeof(float);
  const float* top = clean.data() + static_cast<std::size_t>(height - 1) * width * 4;
  const bool wrote = out->write_image(OIIO::TypeDesc::FLOAT, top, 4 * sizeof(float), -row);
  return finish(*out, path, wrote);
}

void prepare_image_io_thread() noexcept {
  try {
    (void)OIIO::geterror(false);  // reading the thread's (empty) error string creates it
  } catch (...) {
  }
}

}  // namespace strata

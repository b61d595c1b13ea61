// PTM 1.2 reader (HP Labs' polynomial texture maps): RAW RGB, LRGB and LUM layouts.
//
// Header (ASCII, whitespace separated): version ("PTM_1.2"; "PTM_1.1" is read too), format,
// width, height, 6 scales (floats), 6 biases (integers), then the binary payload. A coefficient
// is (byte - bias) * scale in units of 0..255 intensity, terms lu^2, lv^2, lu*lv, lu, lv, 1.
// Rows run bottom to top. Payloads:
//   RGB   3 blocks (red, green, blue), each w*h*6 bytes
//   LRGB  1.2: a block of w*h*6 luminance coefficients, then w*h*3 bytes of RGB;
//         1.1: 9 bytes per pixel (6 coefficients, then RGB)
//   LUM   w*h*6 bytes
#include <cstring>

#include "rti_internal.hpp"

namespace strata {
namespace {

using namespace rti_detail;

bool unsupported_variant(const std::string& format) {
  static const char* const names[] = {"PTM_FORMAT_JPEG_RGB",  "PTM_FORMAT_JPEG_LRGB",  "PTM_FORMAT_JPEGLS_RGB",
                                      "PTM_FORMAT_JPEGLS_LRGB", "PTM_FORMAT_PTM_LUT", "PTM_FORMAT_PTM_C_LUT"};
  for (const char* n : names)
    if (format == n) return true;
  return false;
}

}  // namespace

Status read_ptm(const std::string& path, Rti& out) {
  out = Rti{};
  const std::string what = "PTM '" + path + "'";
  std::vector<unsigned char> data;
  STRATA_TRY(read_whole_file(path, "PTM file", data));
  HeaderCursor cursor(data);
  const std::string version = cursor.token();
  if (version != "PTM_1.2" && version != "PTM_1.1")
    return Status::invalid(what + ": not a PTM file (expected 'PTM_1.2' on the first line, found '" +
                           version.substr(0, 32) + "')");
  const std::string format = cursor.token();
  RtiColor color;
  if (format == "PTM_FORMAT_RGB")
    color = RtiColor::rgb;
  else if (format == "PTM_FORMAT_LRGB")
    color = RtiColor::lrgb;
  else if (format == "PTM_FORMAT_LUM")
    color = RtiColor::lum;
  else if (unsupported_variant(format))
    return Status::invalid(what + ": unsupported variant " + format +
                           " (compressed PTMs are not read; convert it to PTM_FORMAT_LRGB or PTM_FORMAT_RGB, "
                           "e.g. with RTIBuilder or relight)");
  else
    return Status::invalid(what + ": unknown PTM format '" + format.substr(0, 48) + "'");

  long width = 0, height = 0;
  if (!parse_int(cursor.token(), width) || !parse_int(cursor.token(), height))
    return Status::invalid(what + ": the header's width and height are not integers");
  STRATA_TRY(check_rti_size(width, height, color == RtiColor::rgb ? 18 : 9, what));
  double scale[6];
  long bias[6];
  for (double& s : scale)
    if (!parse_float(cursor.token(), s)) return Status::invalid(what + ": the header's 6 scale values are not numbers");
  for (long& b : bias)
    if (!parse_int(cursor.token(), b) || b < -65536 || b > 65536)
      return Status::invalid(what + ": the header's 6 bias values are not integers");
  cursor.end_of_header_line();

  const std::size_t pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  const std::size_t payload = pixels * (color == RtiColor::rgb ? 18 : (color == RtiColor::lrgb ? 9 : 6));
  const std::size_t available = data.size() - std::min(cursor.pos(), data.size());
  if (available < payload) return truncated(what, payload, available);

  out.width = static_cast<int>(width);
  out.height = static_cast<int>(height);
  out.basis = RtiBasis::ptm;
  out.color = color;
  out.terms = 6;
  out.format = format;
  out.coefficients.resize(pixels * static_cast<std::size_t>(out.stride()));
  float norm[6];  // byte -> normalised coefficient: (byte - bias) * scale / 255
  for (int t = 0; t < 6; ++t) norm[t] = static_cast<float>(scale[t] / 255.0);
  const unsigned char* p = data.data() + cursor.pos();
  auto coefficient = [&](unsigned char byte, int t) { return (float(byte) - float(bias[t])) * norm[t]; };
  // rows are bottom-up in the file, as in memory: no flip
  if (color == RtiColor::rgb) {
    for (int c = 0; c < 3; ++c)
      for (std::size_t i = 0; i < pixels; ++i)
        for (int t = 0; t < 6; ++t) out.coefficients[i * 18 + c * 6 + t] = coefficient(*p++, t);
  } else if (color == RtiColor::lum) {
    for (std::size_t i = 0; i < pixels; ++i)
      for (int t = 0; t < 6; ++t) out.coefficients[i * 6 + t] = coefficient(*p++, t);
  } else {
    out.rgb.resize(pixels * 3);
    const bool interleaved = version == "PTM_1.1";
    for (std::size_t i = 0; i < pixels; ++i) {
      for (int t = 0; t < 6; ++t) out.coefficients[i * 6 + t] = coefficient(*p++, t);
      if (interleaved)
        for (int c = 0; c < 3; ++c) out.rgb[i * 3 + c] = float(*p++) / 255.0f;
    }
    if (!interleaved)
      for (std::size_t i = 0; i < pixels * 3; ++i) out.rgb[i] = float(*p++) / 255.0f;
  }
  return {};
}

Status Rti::validate() const {
  if (width <= 0 || height <= 0) return Status::invalid("RTI: empty image");
  if (basis == RtiBasis::ptm && terms != 6) return Status::invalid("RTI: a PTM has 6 terms");
  if (basis == RtiBasis::hsh && terms != 4 && terms != 9)
    return Status::invalid("RTI: HSH of " + std::to_string(terms) + " terms is not supported (4 or 9)");
  if (coefficients.size() != pixel_count() * static_cast<std::size_t>(stride()))
    return Status::invalid("RTI: coefficient array does not match its size");
  if (color == RtiColor::lrgb && rgb.size() != pixel_count() * 3)
    return Status::invalid("RTI: LRGB colour array does not match its size");
  return {};
}

}  // namespace strata

// HSH .rti reader (hemispherical harmonics, as RTIBuilder writes them and RTIViewer reads them).
//
// Header lines: "#HSH1.2" and optional further '#' comment lines, then (ASCII integers)
//   rti type (3 = HSH) / width height channels (3) / terms basis-type element-size (1 byte)
// then binary little-endian float32 scale[terms] and bias[terms], then per pixel (rows bottom
// to top) per channel (R, G, B) `terms` bytes; a coefficient is byte / 255 * scale + bias, in
// 0..1 intensity units.
#include <cstring>

#include "rti_internal.hpp"

namespace strata {
namespace {

using namespace rti_detail;

float read_le_float(const unsigned char* p) {
  const std::uint32_t bits = std::uint32_t(p[0]) | (std::uint32_t(p[1]) << 8) | (std::uint32_t(p[2]) << 16) |
                             (std::uint32_t(p[3]) << 24);
  float f;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}

}  // namespace

Status read_hsh(const std::string& path, Rti& out) {
  out = Rti{};
  const std::string what = "HSH RTI '" + path + "'";
  std::vector<unsigned char> data;
  STRATA_TRY(read_whole_file(path, "RTI file", data));
  HeaderCursor cursor(data);
  const std::string first = cursor.line();
  if (first.compare(0, 4, "#HSH") != 0)
    return Status::invalid(what + ": not an HSH .rti file (expected '#HSH1.2' on the first line)");
  // further comment lines
  for (int guard = 0; guard < 1000 && !cursor.at_end() && data[cursor.pos()] == '#'; ++guard) cursor.line();
  long type = 0, width = 0, height = 0, channels = 0, terms = 0, basis_type = 0, element_size = 0;
  if (!parse_int(cursor.token(), type)) return Status::invalid(what + ": the header's RTI type is not an integer");
  if (type != 3)
    return Status::invalid(what + ": RTI type " + std::to_string(type) +
                           " is not supported (only 3, hemispherical harmonics)");
  if (!parse_int(cursor.token(), width) || !parse_int(cursor.token(), height) || !parse_int(cursor.token(), channels))
    return Status::invalid(what + ": the header's width, height and channels are not integers");
  if (!parse_int(cursor.token(), terms) || !parse_int(cursor.token(), basis_type) ||
      !parse_int(cursor.token(), element_size))
    return Status::invalid(what + ": the header's terms, basis type and element size are not integers");
  if (channels != 3) return Status::invalid(what + ": " + std::to_string(channels) + " colour channels (only 3 are read)");
  if (terms != 4 && terms != 9)
    return Status::invalid(what + ": " + std::to_string(terms) +
                           " HSH terms is not supported (4 = 2nd order, 9 = 3rd order)");
  if (element_size != 1)
    return Status::invalid(what + ": element size " + std::to_string(element_size) + " is not supported (only 1 byte)");
  (void)basis_type;  // 2 = per-channel coefficients, the only layout RTIBuilder writes
  STRATA_TRY(check_rti_size(width, height, int(3 * terms), what));
  cursor.end_of_header_line();

  const std::size_t pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  const std::size_t header = std::size_t(terms) * 8;
  const std::size_t payload = header + pixels * 3 * std::size_t(terms);
  const std::size_t available = data.size() - std::min(cursor.pos(), data.size());
  if (available < payload) return truncated(what, payload, available);
  const unsigned char* p = data.data() + cursor.pos();
  std::vector<float> scale(terms), bias(terms);
  for (long t = 0; t < terms; ++t) scale[t] = read_le_float(p + 4 * t);
  for (long t = 0; t < terms; ++t) bias[t] = read_le_float(p + 4 * (terms + t));
  for (long t = 0; t < terms; ++t)
    if (!std::isfinite(scale[t]) || !std::isfinite(bias[t]) || std::fabs(scale[t]) > 1e6f || std::fabs(bias[t]) > 1e6f)
      return Status::invalid(what + ": scale/bias of term " + std::to_string(t) + " is not a usable number");
  p += header;

  out.width = static_cast<int>(width);
  out.height = static_cast<int>(height);
  out.basis = RtiBasis::hsh;
  out.color = RtiColor::rgb;
  out.terms = static_cast<int>(terms);
  out.format = terms == 4 ? "HSH (2nd order)" : "HSH (3rd order)";
  const std::size_t n = pixels * 3 * std::size_t(terms);
  out.coefficients.resize(n);
  // the file's order (pixel, channel, term; rows bottom-up) is ours
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t t = i % std::size_t(terms);
    out.coefficients[i] = float(p[i]) / 255.0f * scale[t] + bias[t];
  }
  return {};
}

}  // namespace strata

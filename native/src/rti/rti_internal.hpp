// Helpers shared by the RTI readers and writers (not part of the public API).
#pragma once

#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>
#include <system_error>
#include <vector>

#include "strata/image.hpp"
#include "strata/rti.hpp"

namespace strata::rti_detail {

// whole files only up to this size (the largest accepted RTI is far below it)
constexpr std::uint64_t max_file_bytes = std::uint64_t(8) << 30;

inline Status read_whole_file(const std::string& path, const char* what, std::vector<unsigned char>& out) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return Status::io(std::string("cannot open ") + what + " '" + path + "'");
  const std::streamoff size = in.tellg();
  if (size < 0) return Status::io(std::string("cannot read ") + what + " '" + path + "'");
  if (static_cast<std::uint64_t>(size) > max_file_bytes)
    return Status::memory(std::string(what) + " '" + path + "' is larger than 8 GiB; refused");
  out.resize(static_cast<std::size_t>(size));
  in.seekg(0);
  if (size > 0 && !in.read(reinterpret_cast<char*>(out.data()), size))
    return Status::io(std::string("cannot read ") + what + " '" + path + "'");
  return {};
}

// whitespace-separated ASCII tokens at the start of a binary file
class HeaderCursor {
public:
  HeaderCursor(const std::vector<unsigned char>& data, std::size_t pos = 0) : data_(data), pos_(pos) {}
  std::size_t pos() const { return pos_; }
  bool at_end() const { return pos_ >= data_.size(); }

  // next token (at most 256 characters); empty at the end of the data
  std::string token() {
    while (pos_ < data_.size() && is_space(data_[pos_])) ++pos_;
    std::string t;
    while (pos_ < data_.size() && !is_space(data_[pos_]) && t.size() < 256) t.push_back(char(data_[pos_++]));
    return t;
  }
  // the rest of the current line (without CR/LF), then past the line break
  std::string line() {
    std::string t;
    while (pos_ < data_.size() && data_[pos_] != '\n' && t.size() < 4096) {
      if (data_[pos_] != '\r') t.push_back(char(data_[pos_]));
      ++pos_;
    }
    if (pos_ < data_.size() && data_[pos_] == '\n') ++pos_;
    return t;
  }
  // after the last header token: spaces, then one line break (LF or CR LF); binary data follows
  void end_of_header_line() {
    while (pos_ < data_.size() && (data_[pos_] == ' ' || data_[pos_] == '\t')) ++pos_;
    if (pos_ < data_.size() && data_[pos_] == '\r') ++pos_;
    if (pos_ < data_.size() && data_[pos_] == '\n') ++pos_;
  }
  void skip(std::size_t n) { pos_ += n; }

private:
  static bool is_space(unsigned char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }
  const std::vector<unsigned char>& data_;
  std::size_t pos_;
};

inline bool parse_int(const std::string& s, long& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  out = std::strtol(s.c_str(), &end, 10);
  return end && *end == '\0';
}

// from_chars, not strtod: strtod follows LC_NUMERIC, and under a comma-decimal locale it stops at
// the '.' every PTM and HSH header is written with
inline bool parse_float(const std::string& s, double& out) {
  if (s.empty()) return false;
  const char* first = s.data() + (s[0] == '+' ? 1 : 0);  // strtod took a leading '+', from_chars does not
  const auto [end, error] = std::from_chars(first, s.data() + s.size(), out);
  return error == std::errc() && end == s.data() + s.size() && std::isfinite(out);
}

// refuses absurd sizes before anything is allocated
inline Status check_rti_size(long width, long height, int floats_per_pixel, const std::string& what) {
  if (width <= 0 || height <= 0 || width > max_image_side || height > max_image_side)
    return Status::invalid(what + ": image size " + std::to_string(width) + " x " + std::to_string(height) +
                           " is not valid (1 to " + std::to_string(max_image_side) + " pixels a side)");
  const std::size_t pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  if (pixels > max_rti_pixels)
    return Status::memory(what + ": " + std::to_string(width) + " x " + std::to_string(height) +
                          " pixels is more than the " + std::to_string(max_rti_pixels >> 20) +
                          " Mpixels Strata accepts for an RTI");
  const double gib = double(pixels) * floats_per_pixel * 4.0 / double(1u << 30);
  if (gib > 6.0)
    return Status::memory(what + ": the coefficients would need " + std::to_string(int(gib)) +
                          " GiB of memory; the limit is 6 GiB");
  return {};
}

inline Status truncated(const std::string& what, std::size_t need, std::size_t have) {
  return Status::invalid(what + ": the file is truncated: its header promises " + std::to_string(need) +
                         " bytes of coefficients but only " + std::to_string(have) + " follow");
}

// per-term quantisation used by the writers: value = (byte - bias) * scale, covering [min, max] and 0
struct Quant {
  double scale = 1.0, bias = 0.0;
};
inline Quant quant_for(double lo, double hi, bool integer_bias) {
  lo = std::fmin(lo, 0.0);
  hi = std::fmax(hi, 0.0);
  Quant q;
  q.scale = hi > lo ? (hi - lo) / 254.0 : 1.0 / 255.0;
  q.bias = -lo / q.scale;
  if (integer_bias) q.bias = std::round(q.bias);
  return q;
}
inline unsigned char quantize(double value, const Quant& q) {
  const double b = std::round(value / q.scale + q.bias);
  return static_cast<unsigned char>(b < 0 ? 0 : (b > 255 ? 255 : b));
}

}  // namespace strata::rti_detail

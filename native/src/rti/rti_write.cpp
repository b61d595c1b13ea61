// PTM 1.2 and HSH 1.2 writers: the tests' synthetic RTIs, and a way to hand an RTI to other viewers.
#include <charconv>
#include <cstdio>
#include <cstring>

#include "rti_internal.hpp"

namespace strata {
namespace {

using namespace rti_detail;

Status write_bytes(const std::string& path, const std::string& header, const std::vector<unsigned char>& payload) {
  std::ofstream f(path, std::ios::binary);
  if (!f) return Status::io("cannot write '" + path + "'");
  f.write(header.data(), static_cast<std::streamsize>(header.size()));
  f.write(reinterpret_cast<const char*>(payload.data()), static_cast<std::streamsize>(payload.size()));
  if (!f) return Status::io("cannot write '" + path + "' (disk full?)");
  return {};
}

}  // namespace

Status write_ptm(const std::string& path, const Rti& rti) {
  STRATA_TRY(rti.validate());
  if (rti.basis != RtiBasis::ptm) return Status::invalid("PTM writer: the RTI is not a PTM");
  const std::size_t pixels = rti.pixel_count();
  const int functions = rti.functions();
  // one scale/bias per term, shared by the colour channels; coefficients in 0..255 units
  Quant q[6];
  for (int t = 0; t < 6; ++t) {
    double lo = 0, hi = 0;
    for (std::size_t i = 0; i < pixels; ++i)
      for (int c = 0; c < functions; ++c) {
        const double v = rti.pixel(i)[c * 6 + t] * 255.0;
        lo = std::fmin(lo, v);
        hi = std::fmax(hi, v);
      }
    q[t] = quant_for(lo, hi, true);
  }
  std::string header = "PTM_1.2\n";
  header += rti.color == RtiColor::rgb ? "PTM_FORMAT_RGB\n" : rti.color == RtiColor::lrgb ? "PTM_FORMAT_LRGB\n" : "PTM_FORMAT_LUM\n";
  header += std::to_string(rti.width) + "\n" + std::to_string(rti.height) + "\n";
  for (int t = 0; t < 6; ++t) {  // to_chars: the shortest exact form, whatever LC_NUMERIC says
    char buf[64];
    const auto written = std::to_chars(buf, buf + sizeof buf, q[t].scale);
    header.append(buf, written.ptr);
    header += ' ';
  }
  header += "\n";
  for (int t = 0; t < 6; ++t) header += std::to_string(static_cast<long>(q[t].bias)) + " ";
  header += "\n";
  std::vector<unsigned char> payload;
  payload.reserve(pixels * (rti.color == RtiColor::rgb ? 18 : 9));
  if (rti.color == RtiColor::rgb) {
    for (int c = 0; c < 3; ++c)
      for (std::size_t i = 0; i < pixels; ++i)
        for (int t = 0; t < 6; ++t) payload.push_back(quantize(rti.pixel(i)[c * 6 + t] * 255.0, q[t]));
  } else {
    for (std::size_t i = 0; i < pixels; ++i)
      for (int t = 0; t < 6; ++t) payload.push_back(quantize(rti.pixel(i)[t] * 255.0, q[t]));
    if (rti.color == RtiColor::lrgb)
      for (std::size_t i = 0; i < pixels * 3; ++i) {
        const double b = std::round(rti.rgb[i] * 255.0);
        payload.push_back(static_cast<unsigned char>(b < 0 ? 0 : (b > 255 ? 255 : b)));
      }
  }
  return write_bytes(path, header, payload);
}

Status write_hsh(const std::string& path, const Rti& rti) {
  STRATA_TRY(rti.validate());
  if (rti.basis != RtiBasis::hsh || rti.color != RtiColor::rgb)
    return Status::invalid("HSH writer: the RTI is not an RGB hemispherical-harmonics RTI");
  const std::size_t pixels = rti.pixel_count();
  const int terms = rti.terms;
  // value = byte / 255 * scale + bias: scale = max - min, bias = min (per term, over channels)
  std::vector<float> scale(terms), bias(terms);
  for (int t = 0; t < terms; ++t) {
    float lo = 1e30f, hi = -1e30f;
    for (std::size_t i = 0; i < pixels; ++i)
      for (int c = 0; c < 3; ++c) {
        lo = std::fmin(lo, rti.pixel(i)[c * terms + t]);
        hi = std::fmax(hi, rti.pixel(i)[c * terms + t]);
      }
    scale[t] = hi > lo ? hi - lo : 1.0f;
    bias[t] = lo;
  }
  std::string header = "#HSH1.2\n3\n" + std::to_string(rti.width) + " " + std::to_string(rti.height) +
                       " 3\n" + std::to_string(terms) + " 2 1\n";
  std::vector<unsigned char> payload(std::size_t(terms) * 8 + pixels * 3 * terms);
  for (int t = 0; t < terms; ++t) {
    std::memcpy(payload.data() + 4 * t, &scale[t], 4);  // little-endian hosts (x86-64, arm64)
    std::memcpy(payload.data() + 4 * (terms + t), &bias[t], 4);
  }
  unsigned char* p = payload.data() + std::size_t(terms) * 8;
  for (std::size_t i = 0; i < pixels; ++i)
    for (int k = 0; k < 3 * terms; ++k) {
      const int t = k % terms;
      const double b = std::round((rti.pixel(i)[k] - bias[t]) / scale[t] * 255.0);
      *p++ = static_cast<unsigned char>(b < 0 ? 0 : (b > 255 ? 255 : b));
    }
  return write_bytes(path, header, payload);
}

}  // namespace strata

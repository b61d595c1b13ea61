// The section as a drawing: SVG in millimetres, loops filled with the layers' tints, a scale bar
// and the layer names.
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>

#include "strata/section.hpp"
#include "strata/texture_rewrite.hpp"

namespace strata {
namespace {

// millimetres with 4 decimals (0.1 um), locale-independent
std::string mm(double v) {
  if (std::fabs(v) < 5e-5) v = 0.0;
  char buf[48];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, 4).ptr);
}

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string hex_colour(const std::array<float, 3>& linear) {
  const float rgba[4] = {linear[0], linear[1], linear[2], 1.0f};
  const std::array<uint8_t, 4> c = linear_to_srgb8(rgba);
  static const char* digits = "0123456789abcdef";
  std::string s = "#";
  for (int i = 0; i < 3; ++i) {
    s += digits[c[i] >> 4];
    s += digits[c[i] & 15];
  }
  return s;
}

// the longest 1, 2 or 5 x 10^k that fits in `at_most`
double nice_length(double at_most) {
  if (!(at_most > 0.0)) return 1.0;
  const double p = std::pow(10.0, std::floor(std::log10(at_most)));
  for (double f : {5.0, 2.0, 1.0})
    if (f * p <= at_most) return f * p;
  return p;
}

std::string length_label(double length_mm) {
  char buf[48];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, length_mm, std::chars_format::general, 6).ptr) + " mm";
}

}  // namespace

std::string section_svg(const SectionResult& r) {
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  for (const SectionLayer& l : r.layers)
    for (const SectionLoop& loop : l.cut.loops)
      for (std::size_t i = 0; i < loop.point_count(); ++i)
        for (int a = 0; a < 2; ++a) {
          lo[a] = std::min(lo[a], loop.points_mm[i * 2 + a]);
          hi[a] = std::max(hi[a], loop.points_mm[i * 2 + a]);
        }
  const bool empty = lo[0] > hi[0];
  if (empty) lo[0] = lo[1] = 0.0, hi[0] = 100.0, hi[1] = 20.0;
  const double w = std::max(hi[0] - lo[0], 1e-3), h = std::max(hi[1] - lo[1], 1e-3);
  const double size = std::max(w, h);
  const double margin = 0.08 * size, font = size / 28.0, stroke = size / 800.0;
  // svg y = -y (y up in the plane); below the drawing: the scale bar, then one legend row per layer
  const double legend_rows = double(r.layers.size());
  const double x0 = lo[0] - margin, y0 = -hi[1] - margin;
  const double width = w + 2 * margin;
  const double height = h + 2 * margin + font * (3.0 + 1.6 * legend_rows);

  std::string s;
  s += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  s += "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" + mm(width) + "mm\" height=\"" +
       mm(height) + "mm\" viewBox=\"" + mm(x0) + " " + mm(y0) + " " + mm(width) + " " + mm(height) + "\">\n";
  s += "<title>Strata section</title>\n";
  s += "<desc>Section of the layered artifact in the plane's coordinates (x right, y up), in millimetres; "
       "each layer's cut outline filled with its tint, inner layers drawn over outer ones.</desc>\n";
  s += "<rect x=\"" + mm(x0) + "\" y=\"" + mm(y0) + "\" width=\"" + mm(width) + "\" height=\"" + mm(height) +
       "\" fill=\"#ffffff\"/>\n";
  if (empty) {
    s += "<text x=\"" + mm(lo[0]) + "\" y=\"" + mm(-hi[1] / 2) + "\" font-family=\"sans-serif\" font-size=\"" +
         mm(font) + "\">The section plane does not cut the artifact.</text>\n";
  }
  for (const SectionLayer& l : r.layers) {
    const std::string colour = hex_colour(l.tint);
    s += "<g id=\"layer" + std::to_string(l.layer_index) + "\" data-name=\"" + xml_escape(l.name) + "\">\n";
    std::string closed, open;
    for (const SectionLoop& loop : l.cut.loops) {
      std::string& d = loop.closed ? closed : open;
      for (std::size_t i = 0; i < loop.point_count(); ++i) {
        d += i == 0 ? "M" : "L";
        d += mm(loop.points_mm[i * 2]) + " " + mm(-loop.points_mm[i * 2 + 1]);
      }
      if (loop.closed) d += "Z";
    }
    // nonzero fill: a hole (clockwise loop) inside an outline stays unfilled
    if (!closed.empty())
      s += "<path fill=\"" + colour + "\" fill-rule=\"nonzero\" stroke=\"#000000\" stroke-width=\"" + mm(stroke) +
           "\" d=\"" + closed + "\"/>\n";
    if (!open.empty())
      s += "<path fill=\"none\" stroke=\"" + colour + "\" stroke-width=\"" + mm(4 * stroke) + "\" d=\"" + open +
           "\"/>\n";
    s += "</g>\n";
  }
  // scale bar: a round length of about a quarter of the drawing's width
  const double bar = nice_length(0.3 * w);
  const double by = -lo[1] + margin * 0.6;
  s += "<g id=\"scale-bar\">\n";
  s += "<rect x=\"" + mm(lo[0]) + "\" y=\"" + mm(by) + "\" width=\"" + mm(bar) + "\" height=\"" + mm(font * 0.35) +
       "\" fill=\"#000000\"/>\n";
  s += "<text x=\"" + mm(lo[0] + bar + font * 0.5) + "\" y=\"" + mm(by + font * 0.4) +
       "\" font-family=\"sans-serif\" font-size=\"" + mm(font) + "\">" + length_label(bar) + "</text>\n";
  s += "</g>\n";
  s += "<g id=\"legend\" font-family=\"sans-serif\" font-size=\"" + mm(font) + "\">\n";
  for (std::size_t i = 0; i < r.layers.size(); ++i) {
    const SectionLayer& l = r.layers[i];
    const double y = by + font * (1.8 + 1.6 * double(i));
    s += "<rect x=\"" + mm(lo[0]) + "\" y=\"" + mm(y) + "\" width=\"" + mm(font) + "\" height=\"" + mm(font) +
         "\" fill=\"" + hex_colour(l.tint) + "\" stroke=\"#000000\" stroke-width=\"" + mm(stroke) + "\"/>\n";
    s += "<text x=\"" + mm(lo[0] + font * 1.5) + "\" y=\"" + mm(y + font * 0.85) + "\">" + xml_escape(l.name) +
         "</text>\n";
  }
  s += "</g>\n</svg>\n";
  return s;
}

}  // namespace strata

// report.json: what was exported, per layer, in a form both people and scripts read.
#include <cmath>
#include <cstdio>

#include "strata/print_export.hpp"

namespace strata {
namespace {

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += char(c);
        }
    }
  }
  return out + "\"";
}

std::string number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string strings(const std::vector<std::string>& list) {
  std::string out = "[";
  for (std::size_t i = 0; i < list.size(); ++i) out += (i ? ", " : "") + quoted(list[i]);
  return out + "]";
}

std::string edges(const EdgeCheck& e) {
  return "{\"edges\": " + std::to_string(e.edges) + ", \"open_edges\": " + std::to_string(e.open_edges) +
         ", \"non_manifold_edges\": " + std::to_string(e.non_manifold_edges) +
         ", \"misoriented_edges\": " + std::to_string(e.misoriented_edges) +
         ", \"watertight\": " + (e.watertight() ? "true" : "false") + "}";
}

std::string vec3(const std::array<double, 3>& v) {
  return "[" + number(v[0]) + ", " + number(v[1]) + ", " + number(v[2]) + "]";
}

}  // namespace

std::string report_json(const PrintReport& r) {
  std::string out = "{\n";
  out += "  \"generator\": \"Strata " STRATA_VERSION " print export\",\n";
  out += "  \"unit\": \"millimetre\",\n";
  out += "  \"unit_scale_mm\": " + number(r.unit_scale_mm) + ",\n";
  out += "  \"inset\": " + number(r.inset) + ",\n";
  out += "  \"windows\": " + strings(r.windows) + ",\n";
  out += "  \"watertight\": " + std::string(r.watertight() ? "true" : "false") + ",\n";
  out += "  \"seconds\": " + number(r.seconds) + ",\n";
  out += "  \"files\": " + strings(r.files) + ",\n";
  out += "  \"timings_s\": {";
  for (std::size_t i = 0; i < r.timings.size(); ++i)
    out += (i ? ", " : "") + quoted(r.timings[i].first) + ": " + number(r.timings[i].second);
  out += "},\n";
  out += "  \"notes\": " + strings(r.notes) + ",\n";
  out += "  \"layers\": [";
  for (std::size_t i = 0; i < r.layers.size(); ++i) {
    const LayerReport& l = r.layers[i];
    out += i ? ",\n    {" : "\n    {";
    out += "\"name\": " + quoted(l.name);
    out += ", \"index\": " + std::to_string(i);
    out += ", \"triangles_in\": " + std::to_string(l.triangles_in);
    out += ", \"triangles_out\": " + std::to_string(l.triangles_out);
    out += ", \"inside_triangles\": " + std::to_string(l.inside_triangles);
    out += ", \"split_triangles\": " + std::to_string(l.split_triangles);
    out += ",\n     \"texels_rewritten\": " + std::to_string(l.texture.texels_rewritten);
    out += ", \"conflict_texels\": " + std::to_string(l.texture.conflict_texels);
    out += ", \"tile_fallback\": " + std::string(l.texture.tile_fallback ? "true" : "false");
    out += ", \"generated_texture\": " + std::string(l.texture.generated ? "true" : "false");
    out += ", \"texture_size\": [" + std::to_string(l.texture_width) + ", " + std::to_string(l.texture_height) + "]";
    out += ",\n     \"watertight_before\": " + edges(l.before);
    out += ",\n     \"watertight_after\": " + edges(l.after);
    out += ",\n     \"bbox_mm\": {\"min\": " + vec3(l.bbox_min_mm) + ", \"max\": " + vec3(l.bbox_max_mm) + "}";
    out += ",\n     \"skipped_windows\": " + strings(l.skipped_windows);
    out += ", \"notes\": " + strings(l.notes);
    out += ", \"stl\": " + (l.stl_file.empty() ? std::string("null") : quoted(l.stl_file));
    out += ", \"png\": " + (l.png_file.empty() ? std::string("null") : quoted(l.png_file)) + "}";
  }
  out += "\n  ]\n}\n";
  return out;
}

}  // namespace strata

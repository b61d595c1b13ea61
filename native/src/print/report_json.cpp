// report.json: what was exported, per layer, in a form both people and scripts read. Written
// through nlohmann-json: strings escaped as JSON wants, numbers locale-proof and round-trip exact
// (a comma-decimal LC_NUMERIC, where printf writes "0,36", gives valid JSON all the same).
#include <nlohmann/json.hpp>

#include "strata/edge_check.hpp"
#include "strata/print_export.hpp"

namespace strata {
namespace {

using Json = nlohmann::ordered_json;  // keys in the order a reader expects them

Json edges(const EdgeCheck& e) {
  return {{"edges", e.edges},
          {"open_edges", e.open_edges},
          {"non_manifold_edges", e.non_manifold_edges},
          {"misoriented_edges", e.misoriented_edges},
          {"watertight", e.watertight()}};
}

Json vec3(const std::array<double, 3>& v) { return Json::array({v[0], v[1], v[2]}); }

Json file_or_null(const std::string& name) { return name.empty() ? Json(nullptr) : Json(name); }

}  // namespace

std::string report_json(const PrintReport& r) {
  Json out;
  out["generator"] = "Strata " STRATA_VERSION " print export";
  out["unit"] = "millimetre";
  out["unit_scale_mm"] = r.unit_scale_mm;
  out["inset"] = r.inset;
  out["windows"] = r.windows;
  out["watertight"] = r.watertight();
  out["seconds"] = r.seconds;
  out["files"] = r.files;
  Json timings = Json::object();
  for (const auto& [name, seconds] : r.timings) timings[name] = seconds;
  out["timings_s"] = std::move(timings);
  out["notes"] = r.notes;
  Json layers = Json::array();
  for (std::size_t i = 0; i < r.layers.size(); ++i) {
    const LayerReport& l = r.layers[i];
    layers.push_back({{"name", l.name},
                      {"index", i},
                      {"triangles_in", l.triangles_in},
                      {"triangles_out", l.triangles_out},
                      {"inside_triangles", l.inside_triangles},
                      {"split_triangles", l.split_triangles},
                      {"texels_rewritten", l.texture.texels_rewritten},
                      {"conflict_texels", l.texture.conflict_texels},
                      {"tile_fallback", l.texture.tile_fallback},
                      {"generated_texture", l.texture.generated},
                      {"texture_size", {l.texture_width, l.texture_height}},
                      {"watertight_before", edges(l.before)},
                      {"watertight_after", edges(l.after)},
                      {"bbox_mm", {{"min", vec3(l.bbox_min_mm)}, {"max", vec3(l.bbox_max_mm)}}},
                      {"skipped_windows", l.skipped_windows},
                      {"notes", l.notes},
                      {"stl", file_or_null(l.stl_file)},
                      {"png", file_or_null(l.png_file)}});
  }
  out["layers"] = std::move(layers);
  // names come from Blender as UTF-8; a stray invalid byte becomes U+FFFD rather than an error
  return out.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

}  // namespace strata

// The section's numbers as JSON (nlohmann-json: locale-proof, round-trip exact numbers).
#include <nlohmann/json.hpp>

#include "strata/section.hpp"

namespace strata {
namespace {

using Json = nlohmann::ordered_json;  // keys in the order a reader expects them

Json vec3(const double* v) { return Json::array({v[0], v[1], v[2]}); }

}  // namespace

std::string section_json(const SectionResult& r) {
  Json out;
  out["generator"] = "Strata " STRATA_VERSION " section";
  out["unit"] = "millimetre";
  out["unit_scale_mm"] = r.unit_scale_mm;
  const double o_mm[3] = {r.plane.origin[0] * r.unit_scale_mm, r.plane.origin[1] * r.unit_scale_mm,
                          r.plane.origin[2] * r.unit_scale_mm};
  out["plane"] = {{"origin_mm", vec3(o_mm)}, {"x_axis", vec3(r.plane.u)}, {"y_axis", vec3(r.plane.v)},
                  {"removed_side", vec3(r.plane.n)}};
  out["empty"] = r.empty();
  out["files"] = r.files;
  out["notes"] = r.notes;
  Json layers = Json::array();
  for (const SectionLayer& l : r.layers) {
    Json loops = Json::array(), open = Json::array();
    for (const SectionLoop& loop : l.cut.loops) {
      Json points = Json::array();
      for (std::size_t i = 0; i < loop.point_count(); ++i)
        points.push_back({loop.points_mm[i * 2], loop.points_mm[i * 2 + 1]});
      Json item = {{"length_mm", loop.length_mm}};
      if (loop.closed) item["area_mm2"] = loop.area_mm2;
      item["point_count"] = loop.point_count();
      item["points_mm"] = std::move(points);
      (loop.closed ? loops : open).push_back(std::move(item));
    }
    layers.push_back({{"name", l.name},
                      {"index", l.layer_index},
                      {"tint", {l.tint[0], l.tint[1], l.tint[2]}},
                      {"loop_count", loops.size()},
                      {"enclosed_area_mm2", l.enclosed_area_mm2},
                      {"band_area_mm2", l.band_area_mm2},
                      {"cut_triangles", l.cut.cut_triangles},
                      {"in_plane_triangles", l.cut.in_plane_triangles},
                      {"open_polyline_count", open.size()},
                      {"closed", open.empty() && l.cut.non_manifold_crossings == 0},
                      {"notes", l.notes},
                      {"loops", std::move(loops)},
                      {"open_polylines", std::move(open)}});
  }
  out["layers"] = std::move(layers);
  // names come from Blender as UTF-8; a stray invalid byte becomes U+FFFD rather than an error
  return out.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

}  // namespace strata

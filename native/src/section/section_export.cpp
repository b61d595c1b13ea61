// The section of the whole artifact (layers in parallel) and its all-or-nothing SVG + JSON export.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>

#include "strata/output_files.hpp"
#include "strata/section.hpp"
#include "strata/workers.hpp"

namespace strata {
namespace {

std::string number(double v) {
  char buf[32];  // notes only (the JSON has the exact numbers); locale-independent
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 6).ptr);
}

Status check_input(const SectionInput& in, const std::string& what) {
  STRATA_TRY(in.mesh.validate(what));
  for (std::size_t i = 0; i < in.mesh.vertex_count * 3; ++i)
    if (!std::isfinite(in.mesh.positions[i]))
      return Status::invalid(what + ": vertex " + std::to_string(i / 3) +
                             " has a non-finite coordinate (NaN or Inf); fix the mesh before cutting it");
  return {};
}

std::string base_name(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

std::string folder_of(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

}  // namespace

Status compute_section(const std::vector<SectionInput>& inputs, const SectionPlane& plane, double unit_scale_mm,
                       SectionResult& out, Progress* progress, int threads) {
  out = SectionResult{};
  out.plane = plane;
  out.unit_scale_mm = unit_scale_mm;
  if (!std::isfinite(unit_scale_mm) || unit_scale_mm <= 0.0)
    return Status::invalid("unit_scale_mm must be a positive number (millimetres per scene unit)");
  if (inputs.empty()) return Status::invalid("layers: there is no layer to cut");
  for (std::size_t i = 0; i < inputs.size(); ++i) STRATA_TRY(check_input(inputs[i], "layer '" + inputs[i].name + "'"));

  std::vector<SectionCut> cuts(inputs.size());
  STRATA_TRY(parallel_for(
      "cutting the layers", inputs.size(), worker_threads(threads),
      [&](std::size_t i, int) { return section_mesh(inputs[i].mesh, plane, unit_scale_mm, cuts[i]); }, progress,
      0.0, 0.9));

  // objects of one layer index form one layer, outermost first
  std::map<int, std::vector<std::size_t>> by_index;
  for (std::size_t i = 0; i < inputs.size(); ++i)
    by_index[inputs[i].layer_index >= 0 ? inputs[i].layer_index : int(i)].push_back(i);
  for (const auto& [index, members] : by_index) {
    SectionLayer layer;
    layer.layer_index = index;
    layer.tint = inputs[members.front()].tint;
    std::size_t in_plane = 0, open = 0, non_manifold = 0;
    for (std::size_t m : members) {
      if (!layer.name.empty()) layer.name += ", ";
      layer.name += inputs[m].name;
      SectionCut& c = cuts[m];
      in_plane += c.in_plane_triangles;
      open += c.open_polylines();
      non_manifold += c.non_manifold_crossings;
      layer.cut.cut_triangles += c.cut_triangles;
      layer.cut.in_plane_triangles += c.in_plane_triangles;
      layer.cut.non_manifold_crossings += c.non_manifold_crossings;
      layer.cut.degenerate_loops += c.degenerate_loops;
      for (SectionLoop& l : c.loops) layer.cut.loops.push_back(std::move(l));
    }
    std::stable_partition(layer.cut.loops.begin(), layer.cut.loops.end(), [](const SectionLoop& l) { return l.closed; });
    for (const SectionLoop& l : layer.cut.loops) layer.enclosed_area_mm2 += l.area_mm2;
    if (in_plane)
      layer.notes.push_back(std::to_string(in_plane) +
                            " triangles lie exactly in the section plane: they count as removed, and the outline "
                            "follows their edge");
    if (open)
      layer.notes.push_back("the layer is open where the plane cuts it: " + std::to_string(open) +
                            " open polylines are drawn as lines, not filled, and add no area (only its closed "
                            "loops are capped)");
    if (non_manifold)
      layer.notes.push_back(std::to_string(non_manifold) +
                            " crossings lie on non-manifold edges (more than two triangles): the loops there are "
                            "joined in an arbitrary order");
    out.layers.push_back(std::move(layer));
  }
  for (std::size_t i = 0; i < out.layers.size(); ++i) {
    SectionLayer& l = out.layers[i];
    const double inner = i + 1 < out.layers.size() ? out.layers[i + 1].enclosed_area_mm2 : 0.0;
    l.band_area_mm2 = l.enclosed_area_mm2 - inner;
    if (l.band_area_mm2 < 0.0 && l.cut.open_polylines() == 0 && (i + 1 >= out.layers.size() ||
                                                                 out.layers[i + 1].cut.open_polylines() == 0))
      l.notes.push_back("the next inner layer's section is larger than this one's (band area " +
                        number(l.band_area_mm2) + " mm2): the layers are not nested where the plane cuts them");
    if (l.cut.loops.empty()) l.notes.push_back("the plane does not cut this layer");
  }
  if (out.empty())
    out.notes.push_back("the section plane does not cut the artifact: there is nothing to draw; move the section "
                        "empty into the artifact");
  Progress::step(progress, 0.95);
  return {};
}

Status export_section(const std::vector<SectionInput>& inputs, const float* plane_matrix, const std::string& plane_name,
                      const SectionExportOptions& options, SectionResult& result, Progress* progress) {
  result = SectionResult{};
  const std::string& svg = options.svg_path;
  const std::string file = base_name(svg);
  if (svg.empty()) return Status::invalid("filepath: no SVG file given");
  if (file.size() <= 4 || file.compare(file.size() - 4, 4, ".svg") != 0)
    return Status::invalid("filepath '" + svg + "' must be an .svg file");
  SectionPlane plane;
  STRATA_TRY(make_section_plane(plane_matrix, "section '" + plane_name + "'", plane));
  STRATA_TRY(compute_section(inputs, plane, options.unit_scale_mm, result, progress, options.threads));

  const std::string json_name = file.substr(0, file.size() - 4) + ".json";
  OutputFiles outputs(folder_of(svg));
  STRATA_TRY(outputs.prepare());
  const std::string svg_temp = outputs.add(file), json_temp = outputs.add(json_name);
  result.files = {file, json_name};
  const std::string svg_text = section_svg(result), json_text = section_json(result);
  STRATA_TRY(write_file(svg_temp, svg_text.data(), svg_text.size()));
  STRATA_TRY(write_file(json_temp, json_text.data(), json_text.size()));
  if (Progress::cancelled(progress)) return Status::cancelled();
  STRATA_TRY(outputs.commit());
  Progress::step(progress, 1.0);
  return {};
}

}  // namespace strata

// The sectioned print: each layer's band on the kept side as a closed solid (kept outer surface,
// kept inner surface reversed, the cap ring between their loops), one STL per band and one 3MF
// with every band as an object of its own colour, all or nothing.
#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Constrained_triangulation_face_base_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <nlohmann/json.hpp>

#include <array>
#include <chrono>
#include <cstring>
#include <unordered_map>
#include <cctype>
#include <cmath>
#include <list>
#include <map>

#include "section_internal.hpp"
#include "strata/output_files.hpp"
#include "strata/print_export.hpp"
#include "strata/section.hpp"
#include "strata/texture_rewrite.hpp"
#include "strata/workers.hpp"

namespace strata {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
struct PointIndex {
  uint32_t value = 0;  // 1 + index into the cap's 3D points; 0: not set yet
};
using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<PointIndex, Kernel>;
using FaceInfo = CGAL::Triangulation_face_base_with_info_2<int, Kernel>;  // nesting depth
using FaceBase = CGAL::Constrained_triangulation_face_base_2<Kernel, FaceInfo>;
using Tds = CGAL::Triangulation_data_structure_2<VertexBase, FaceBase>;
// crossing constraints are an error here (layers that cross in the plane), not a construction
using Cdt = CGAL::Constrained_Delaunay_triangulation_2<Kernel, Tds, CGAL::No_constraint_intersection_tag>;

// a band as a triangle soup of exact (double) points in scene units; welded when written
struct Soup {
  std::vector<double> points;  // 9 per triangle
  void add(const double* a, const double* b, const double* c) {
    points.insert(points.end(), a, a + 3);
    points.insert(points.end(), b, b + 3);
    points.insert(points.end(), c, c + 3);
  }
  std::size_t triangles() const { return points.size() / 9; }
};

struct LayerGeometry {
  std::vector<float> positions;
  std::vector<int32_t> tris;
  MeshView view;
  SectionCut cut;
  Soup kept;  // the kept part of the surface, outward
};

// the kept part of the surface: whole triangles below the plane, and the kept polygon of each
// cut triangle (its vertices below, the crossings: the loops' very points) as a fan
void kept_surface(const MeshView& mesh, const SectionPlane& plane, Soup& out) {
  const std::vector<uint32_t> weld = weld_vertices(mesh.positions, mesh.vertex_count);
  std::vector<double> d(mesh.vertex_count);
  for (std::size_t v = 0; v < mesh.vertex_count; ++v) d[v] = plane.distance(mesh.position(v));
  for (std::size_t t = 0; t < mesh.triangle_count; ++t) {
    uint32_t w[3];
    for (int k = 0; k < 3; ++k) w[k] = weld[mesh.vertex(t, k)];
    if (w[0] == w[1] || w[1] == w[2] || w[0] == w[2]) continue;
    double poly[4][3];
    int n = 0;
    auto push = [&](const double* p) {
      if (n > 0 && std::equal(p, p + 3, poly[n - 1])) return;  // a crossing at a vertex
      std::copy(p, p + 3, poly[n++]);
    };
    for (int k = 0; k < 3; ++k) {
      const int j = (k + 1) % 3;
      const float* p = mesh.position(w[k]);
      const bool removed_k = d[w[k]] >= 0.0, removed_j = d[w[j]] >= 0.0;
      if (!removed_k) {
        const double pk[3] = {p[0], p[1], p[2]};
        push(pk);
      }
      if (removed_k != removed_j) {
        double x[3];
        section_detail::crossing(p, mesh.position(w[j]), d[w[k]], d[w[j]], x);
        push(x);
      }
    }
    if (n > 1 && std::equal(poly[0], poly[0] + 3, poly[n - 1])) --n;
    for (int k = 1; k + 1 < n; ++k) out.add(poly[0], poly[k], poly[k + 1]);
  }
}

void mark_domains(Cdt& cdt, Cdt::Face_handle start, int depth, std::list<Cdt::Edge>& border) {
  if (start->info() != -1) return;
  std::list<Cdt::Face_handle> queue{start};
  while (!queue.empty()) {
    Cdt::Face_handle f = queue.front();
    queue.pop_front();
    if (f->info() != -1) continue;
    f->info() = depth;
    for (int i = 0; i < 3; ++i) {
      Cdt::Face_handle n = f->neighbor(i);
      if (n->info() != -1) continue;
      if (cdt.is_constrained(Cdt::Edge(f, i))) border.emplace_back(f, i);
      else queue.push_back(n);
    }
  }
}

// the cap between `outer`'s closed loops and `inner`'s (may be null: the core's whole section):
// the faces of odd nesting depth of the constrained triangulation of all their loops,
// counter-clockwise seen from the removed side (the cap's outward normal)
Status cap(const SectionCut& outer, const SectionCut* inner, const std::string& what, Soup& out, double& area_mm2,
           std::size_t& triangles, std::vector<std::pair<const double*, const double*>>& aliases) {
  area_mm2 = 0.0;
  triangles = 0;
  std::vector<const double*> points;  // 3D point of each vertex info
  Cdt cdt;
  try {
    for (const SectionCut* cut : {&outer, inner}) {
      if (!cut) continue;
      for (const SectionLoop& loop : cut->loops) {
        if (!loop.closed) continue;
        const std::size_t m = loop.point_count();
        std::vector<Cdt::Vertex_handle> handles(m);
        for (std::size_t i = 0; i < m; ++i) {
          handles[i] = cdt.insert(Kernel::Point_2(loop.points_mm[i * 2], loop.points_mm[i * 2 + 1]));
          const double* p = &loop.points[i * 3];
          if (handles[i]->info().value == 0) {  // a new vertex
            points.push_back(p);
            handles[i]->info().value = uint32_t(points.size());
          } else if (!std::equal(p, p + 3, points[handles[i]->info().value - 1])) {
            // two crossings a rounding error apart (a cut within 1e-16 of a vertex) are one
            // vertex of the triangulation: the band uses that one for both
            aliases.emplace_back(p, points[handles[i]->info().value - 1]);
          }
        }
        for (std::size_t i = 0; i < m; ++i)
          if (handles[i] != handles[(i + 1) % m]) cdt.insert_constraint(handles[i], handles[(i + 1) % m]);
      }
    }
  } catch (const std::exception&) {
    return Status::invalid(what + ": its section crosses or touches the next inner layer's, or itself, in the plane "
                                  "(the layers are not strictly nested there), so the band between them is not a "
                                  "solid; move the section or fix the layers");
  }
  for (Cdt::Face_handle f : cdt.all_face_handles()) f->info() = -1;
  std::list<Cdt::Edge> border;
  mark_domains(cdt, cdt.infinite_face(), 0, border);
  while (!border.empty()) {
    const Cdt::Edge e = border.front();
    border.pop_front();
    Cdt::Face_handle n = e.first->neighbor(e.second);
    if (n->info() == -1) mark_domains(cdt, n, e.first->info() + 1, border);
  }
  for (Cdt::Face_handle f : cdt.finite_face_handles()) {
    if (f->info() % 2 != 1) continue;
    const double* p[3];
    for (int k = 0; k < 3; ++k) p[k] = points[f->vertex(k)->info().value - 1];
    out.add(p[0], p[1], p[2]);
    const Kernel::Point_2 &a = f->vertex(0)->point(), &b = f->vertex(1)->point(), &c = f->vertex(2)->point();
    area_mm2 += 0.5 * ((b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y()));
    ++triangles;
  }
  return {};
}

// every soup point equal to an alias's first point becomes its second
void apply_aliases(const std::vector<std::pair<const double*, const double*>>& aliases, Soup& soup) {
  if (aliases.empty()) return;
  struct Hash {
    std::size_t operator()(const std::array<double, 3>& p) const {
      uint64_t h = 0;
      for (double v : p) {
        uint64_t bits;
        std::memcpy(&bits, &v, sizeof bits);
        h = (h ^ bits) * 0x9E3779B97F4A7C15ull;
      }
      return std::size_t(h ^ (h >> 29));
    }
  };
  std::unordered_map<std::array<double, 3>, std::array<double, 3>, Hash> to;
  for (const auto& [from, rep] : aliases) to[{from[0], from[1], from[2]}] = {rep[0], rep[1], rep[2]};
  for (std::size_t i = 0; i < soup.points.size(); i += 3) {
    auto it = to.find({soup.points[i], soup.points[i + 1], soup.points[i + 2]});
    if (it != to.end()) std::copy(it->second.begin(), it->second.end(), soup.points.begin() + std::ptrdiff_t(i));
  }
}

// the soup welded by its millimetre position (as written), collapsed triangles dropped
void to_print_mesh(const Soup& soup, double scale, const std::string& name, PrintMesh& out) {
  out = PrintMesh{};
  out.name = name;
  const std::size_t nv = soup.points.size() / 3;
  std::vector<float> mm(nv * 3);
  for (std::size_t i = 0; i < nv * 3; ++i) mm[i] = float(soup.points[i] * scale);
  const std::vector<uint32_t> weld = weld_vertices(mm.data(), nv, 1.0f);
  std::vector<int32_t> remap(nv, -1);
  for (std::size_t t = 0; t < nv / 3; ++t) {
    const uint32_t v[3] = {weld[t * 3], weld[t * 3 + 1], weld[t * 3 + 2]};
    if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) continue;
    for (uint32_t w : v) {
      int32_t& r = remap[w];
      if (r < 0) {
        r = int32_t(out.positions_mm.size() / 3);
        out.positions_mm.insert(out.positions_mm.end(), &mm[std::size_t(w) * 3], &mm[std::size_t(w) * 3] + 3);
      }
      out.tri_vertices.push_back(r);
    }
  }
  out.tri_materials.assign(out.triangle_count(), 0);
}

std::string file_token(const std::string& s) {
  std::string t;
  for (unsigned char c : s) t += (std::isalnum(c) || c == '-' || c == '_' || c == '.') ? char(c) : '_';
  while (!t.empty() && t.front() == '.') t.erase(0, 1);
  if (t.size() > 80) t.resize(80);
  return t.empty() ? "layer" : t;
}

std::string report_json(const SectionPrintReport& r) {
  using Json = nlohmann::ordered_json;
  Json out;
  out["generator"] = "Strata " STRATA_VERSION " sectioned print";
  out["unit"] = "millimetre";
  out["watertight"] = r.watertight();
  out["seconds"] = r.seconds;
  out["files"] = r.files;
  out["notes"] = r.notes;
  Json timings = Json::object();
  for (const auto& [name, seconds] : r.timings) timings[name] = seconds;
  out["timings_s"] = std::move(timings);
  Json bands = Json::array();
  for (const SectionBand& b : r.bands)
    bands.push_back({{"name", b.name},
                     {"index", b.layer_index},
                     {"triangles", b.triangles},
                     {"cap_triangles", b.cap_triangles},
                     {"cap_area_mm2", b.cap_area_mm2},
                     {"open_edges", b.edges.open_edges},
                     {"non_manifold_edges", b.edges.non_manifold_edges},
                     {"misoriented_edges", b.edges.misoriented_edges},
                     {"watertight", b.edges.watertight()},
                     {"stl", b.stl_file.empty() ? Json(nullptr) : Json(b.stl_file)},
                     {"notes", b.notes}});
  out["bands"] = std::move(bands);
  return out.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

}  // namespace

bool SectionPrintReport::watertight() const {
  for (const SectionBand& b : bands)
    if (b.triangles > 0 && !b.edges.watertight()) return false;
  return true;
}

Status export_section_print(const std::vector<SectionInput>& inputs, const float* plane_matrix,
                            const std::string& plane_name, const SectionPrintOptions& options,
                            SectionPrintReport& report, Progress* progress) {
  const auto started = std::chrono::steady_clock::now();
  report = SectionPrintReport{};
  if (options.directory.empty()) return Status::invalid("directory: no export folder given");
  const double scale = options.unit_scale_mm;
  if (!std::isfinite(scale) || scale <= 0.0)
    return Status::invalid("unit_scale_mm must be a positive number (millimetres per scene unit)");
  if (inputs.empty()) return Status::invalid("layers: there is no layer to print");
  SectionPlane plane;
  STRATA_TRY(make_section_plane(plane_matrix, "section '" + plane_name + "'", plane));

  // objects of one layer index form one layer, outermost first
  std::map<int, std::vector<std::size_t>> by_index;
  for (std::size_t i = 0; i < inputs.size(); ++i)
    by_index[inputs[i].layer_index >= 0 ? inputs[i].layer_index : int(i)].push_back(i);
  std::vector<LayerGeometry> layers(by_index.size());
  std::vector<SectionBand> bands(by_index.size());
  std::vector<std::array<uint8_t, 3>> colours;
  {
    std::size_t li = 0;
    for (const auto& [index, members] : by_index) {
      LayerGeometry& g = layers[li];
      SectionBand& b = bands[li];
      b.layer_index = index;
      for (std::size_t m : members) {
        const SectionInput& in = inputs[m];
        const std::string what = "layer '" + in.name + "'";
        STRATA_TRY(in.mesh.validate(what));
        for (std::size_t k = 0; k < in.mesh.vertex_count * 3; ++k)
          if (!std::isfinite(in.mesh.positions[k]))
            return Status::invalid(what + ": vertex " + std::to_string(k / 3) + " has a non-finite coordinate");
        if (!b.name.empty()) b.name += ", ";
        b.name += in.name;
        const int32_t offset = int32_t(g.positions.size() / 3);
        g.positions.insert(g.positions.end(), in.mesh.positions, in.mesh.positions + in.mesh.vertex_count * 3);
        for (std::size_t t = 0; t < in.mesh.triangle_count; ++t)
          for (int k = 0; k < 3; ++k) g.tris.push_back(int32_t(in.mesh.vertex(t, k)) + offset);
      }
      g.view.positions = g.positions.data();
      g.view.vertex_count = g.positions.size() / 3;
      g.view.tri_vertices = g.tris.data();
      g.view.triangle_count = g.tris.size() / 3;
      g.view.loop_count = g.tris.size();
      const EdgeCheck e = check_edges(g.view.positions, g.view.vertex_count, g.view.tri_vertices, g.view.triangle_count);
      if (!e.watertight())
        return Status::invalid("layer '" + b.name + "' is not closed (" + std::to_string(e.open_edges) + " open, " +
                               std::to_string(e.non_manifold_edges) +
                               " non-manifold edges): a printed band needs closed layers; repair the mesh (e.g. "
                               "Mesh > Clean Up > Fill Holes, Merge by Distance)");
      const auto& tint = inputs[members.front()].tint;
      const float rgba[4] = {tint[0], tint[1], tint[2], 1.0f};
      const auto c = linear_to_srgb8(rgba);
      colours.push_back({c[0], c[1], c[2]});
      ++li;
    }
  }

  auto stage = [&, last = started](const char* name) mutable {
    const auto now = std::chrono::steady_clock::now();
    report.timings.emplace_back(name, std::chrono::duration<double>(now - last).count());
    last = now;
  };
  stage("checking the layers");
  // per layer: its loops and its kept surface; then per band: outer + inner reversed + cap
  STRATA_TRY(parallel_for("cutting the layers", layers.size(), worker_threads(options.threads), [&](std::size_t i, int) {
    STRATA_TRY(section_mesh(layers[i].view, plane, scale, layers[i].cut));
    kept_surface(layers[i].view, plane, layers[i].kept);
    return Status{};
  }, progress, 0.0, 0.4));
  stage("loops and kept surfaces");
  std::vector<PrintMesh> meshes(layers.size());
  STRATA_TRY(parallel_for("building the bands", layers.size(), worker_threads(options.threads), [&](std::size_t i, int) {
    Soup band = layers[i].kept;
    const LayerGeometry* inner = i + 1 < layers.size() ? &layers[i + 1] : nullptr;
    if (inner) {
      const std::vector<double>& p = inner->kept.points;
      for (std::size_t t = 0; t < inner->kept.triangles(); ++t) band.add(&p[t * 9], &p[t * 9 + 6], &p[t * 9 + 3]);
    }
    std::vector<std::pair<const double*, const double*>> aliases;
    STRATA_TRY(cap(layers[i].cut, inner ? &inner->cut : nullptr, "layer '" + bands[i].name + "'", band,
                   bands[i].cap_area_mm2, bands[i].cap_triangles, aliases));
    apply_aliases(aliases, band);
    to_print_mesh(band, scale, bands[i].name, meshes[i]);
    bands[i].triangles = meshes[i].triangle_count();
    bands[i].edges = check_edges(meshes[i].positions_mm.data(), meshes[i].vertex_count(),
                                 meshes[i].tri_vertices.data(), meshes[i].triangle_count());
    if (bands[i].triangles == 0) bands[i].notes.push_back("nothing of this band is on the kept side: not written");
    else if (layers[i].cut.loops.empty())
      bands[i].notes.push_back("the plane does not cut this layer: its band is the whole shell, uncut");
    else if (!bands[i].edges.watertight())
      bands[i].notes.push_back("the band is not closed although its layers are: please report this");
    return Status{};
  }, progress, 0.4, 0.7));
  stage("bands: caps, weld, edge check");

  OutputFiles outputs(options.directory);
  STRATA_TRY(outputs.prepare());
  std::vector<std::string> stl_temp(layers.size());
  std::vector<const PrintMesh*> written;
  std::vector<std::array<uint8_t, 3>> written_colours;
  for (std::size_t i = 0; i < layers.size(); ++i) {
    if (bands[i].triangles == 0) continue;
    bands[i].stl_file = "band" + std::to_string(i) + "_" + file_token(bands[i].name) + ".stl";
    stl_temp[i] = outputs.add(bands[i].stl_file);
    report.files.push_back(bands[i].stl_file);
    written.push_back(&meshes[i]);
    written_colours.push_back(colours[i]);
  }
  std::string threemf_temp;
  if (!written.empty()) {
    threemf_temp = outputs.add("section.3mf");
    report.files.push_back("section.3mf");
  } else {
    report.notes.push_back("the section removes the whole artifact: there is nothing to print; move the section "
                           "empty or turn it over");
  }
  const std::string json_temp = outputs.add("section_print.json");
  report.files.push_back("section_print.json");
  STRATA_TRY(parallel_for("writing the band STLs", layers.size(), worker_threads(options.threads), [&](std::size_t i, int) {
    return stl_temp[i].empty() ? Status{} : write_stl(stl_temp[i], meshes[i]);
  }, progress, 0.7, 0.85));
  stage("STL files");
  if (!written.empty()) STRATA_TRY(write_3mf_coloured(threemf_temp, written, written_colours, options.threads));
  stage("3MF");
  report.bands = std::move(bands);
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  const std::string json = report_json(report);
  STRATA_TRY(write_file(json_temp, json.data(), json.size()));
  if (Progress::cancelled(progress)) return Status::cancelled();
  STRATA_TRY(outputs.commit());
  Progress::step(progress, 1.0);
  return {};
}

}  // namespace strata

// Strata core: cutting the layered artifact with a plane (the section view, docs/section.md).
//
// The section plane is an Empty's local XY plane, given by its 4x4 world matrix (16 floats,
// row-major, as mathutils rows); the side its +Z axis points to is removed. The plane's 2D
// coordinates are the Empty's local X and Y directions made orthonormal (X first), in millimetres
// (scene units * unit_scale_mm), with the origin at the Empty's location.
//
// Loops are the exact intersections of each triangle with the plane, joined end to end. A vertex
// exactly on the plane counts as on the removed side (d >= 0), so every edge is crossed at most
// once and every triangle that has vertices on both sides gives exactly one segment: a cut
// through a vertex or along an edge gives the same loops whichever triangles meet there, and a
// triangle lying in the plane belongs to the removed part (its neighbours' crossings then trace
// its outline). A crossing is computed from the edge's endpoints in canonical order (the
// lexicographically lower position first), so the two triangles of an edge, and two layers that
// share a vertex, get bit-identical points (as the print export's clip does, clip.hpp).
//
// Orientation: a segment runs so that, seen from the removed side (+Z), the kept solid's cap is
// on its left: the outline of a closed, outward-oriented layer is counter-clockwise in the plane's
// coordinates (positive area) and a hole in it clockwise (negative area).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "strata/edge_check.hpp"
#include "strata/mesh.hpp"
#include "strata/progress.hpp"
#include "strata/status.hpp"

namespace strata {

struct SectionPlane {
  double origin[3]{};  // world, scene units
  double u[3]{}, v[3]{}, n[3]{};  // orthonormal, u x v = n; n points to the removed side
  // signed distance of a world point (scene units): > 0 removed, < 0 kept
  double distance(const float* p) const {
    return (double(p[0]) - origin[0]) * n[0] + (double(p[1]) - origin[1]) * n[1] + (double(p[2]) - origin[2]) * n[2];
  }
};

// the plane of an Empty's row-major world matrix. Refuses a non-finite value, a projective bottom
// row, and a zero (or near-zero) scale on any axis, naming the section by `what`.
Status make_section_plane(const float* matrix, const std::string& what, SectionPlane& out);

// one closed loop (or an open polyline where the layer is open) of a layer's cut
struct SectionLoop {
  std::vector<double> points_mm;  // 2 per point: the plane's (x, y) in mm; the first is not repeated
  std::vector<double> points;     // 3 per point: the same crossings in world space (scene units)
  std::vector<uint64_t> edges;    // per point: the welded edge (lo << 32 | hi) it lies on
  bool closed = true;
  double length_mm = 0.0;  // perimeter (closed) or length (open)
  double area_mm2 = 0.0;   // signed enclosed area (closed loops only; 0 for open polylines)
  std::size_t point_count() const { return points_mm.size() / 2; }
};

// one object's cut
struct SectionCut {
  std::vector<SectionLoop> loops;      // closed loops first, then open polylines
  std::size_t cut_triangles = 0;       // triangles with vertices on both sides
  std::size_t in_plane_triangles = 0;  // triangles lying exactly in the plane
  std::size_t non_manifold_crossings = 0;  // crossings shared by more than two triangles
  std::size_t degenerate_loops = 0;    // loops that collapsed to a point or a line (touching cuts)
  std::size_t closed_loops() const;
  std::size_t open_polylines() const { return loops.size() - closed_loops(); }
};

// the cut of one mesh (world space, finite positions: validated by the caller)
Status section_mesh(const MeshView& mesh, const SectionPlane& plane, double unit_scale_mm, SectionCut& out);

struct SectionInput {
  std::string name;         // the object's name
  int layer_index = -1;     // objects with the same index form one layer; -1: its position
  MeshView mesh;            // world space, scene units
  std::array<float, 3> tint{0.8f, 0.8f, 0.8f};  // linear RGB (Object.strata.tint)
};

struct SectionLayer {
  std::string name;  // the objects' names, ", "-joined
  int layer_index = 0;
  std::array<float, 3> tint{};
  SectionCut cut;            // every object's loops
  double enclosed_area_mm2 = 0.0;  // sum of the closed loops' signed areas
  double band_area_mm2 = 0.0;      // enclosed minus the next inner layer's enclosed (innermost: enclosed)
  std::vector<std::string> notes;
};

struct SectionResult {
  SectionPlane plane;
  double unit_scale_mm = 1000.0;
  std::vector<SectionLayer> layers;  // outermost first
  std::vector<std::string> notes;
  std::vector<std::string> files;    // final names written (no folder)
  bool empty() const;                // no layer has a loop: the plane misses the artifact
};

// the cut of every layer (objects grouped by layer index, outermost first), in parallel
Status compute_section(const std::vector<SectionInput>& inputs, const SectionPlane& plane, double unit_scale_mm,
                       SectionResult& out, Progress* progress = nullptr, int threads = 0);

// the drawing: loops filled with the tints (inner layers over outer), a scale bar, a legend of
// layer names; the SVG's user unit is the millimetre
std::string section_svg(const SectionResult& result);
// the JSON: per layer its loops (length, area, points), enclosed and band areas, notes
std::string section_json(const SectionResult& result);

struct SectionExportOptions {
  std::string svg_path;        // must end in ".svg"; the JSON goes next to it (same stem, ".json")
  double unit_scale_mm = 1000.0;
  int threads = 0;
};

// the whole section export: computes the cut, writes the SVG and the JSON, both or neither.
// A plane that misses the artifact is not an error: both files say so (result.empty()).
Status export_section(const std::vector<SectionInput>& inputs, const float* plane_matrix,
                      const std::string& plane_name, const SectionExportOptions& options, SectionResult& result,
                      Progress* progress = nullptr);

// --- the sectioned print (docs/section.md): each layer's band on the kept side as a closed solid

struct SectionPrintOptions {
  std::string directory;  // created if missing (and removed again if the export fails)
  double unit_scale_mm = 1000.0;
  int threads = 0;
};

struct SectionBand {
  std::string name;  // the layer's
  int layer_index = 0;
  std::size_t triangles = 0;
  std::size_t cap_triangles = 0;
  double cap_area_mm2 = 0.0;  // the band's area in the plane (the ring between its loops)
  EdgeCheck edges;            // of the written solid, welded by its millimetre positions
  std::string stl_file;       // final name, empty when the band is empty (nothing kept)
  std::vector<std::string> notes;
};

struct SectionPrintReport {
  std::vector<SectionBand> bands;  // outermost first; the last is the innermost core
  std::vector<std::string> files;  // final names written, section_print.json last
  std::vector<std::string> notes;
  double seconds = 0.0;
  std::vector<std::pair<std::string, double>> timings;  // seconds per stage
  bool watertight() const;
};

// writes into options.directory: per band band<i>_<name>.stl, section.3mf (every band an object
// with its tint as base material) and section_print.json; all or nothing. Each band is the kept
// part of its layer's surface, the kept part of the next inner layer's surface reversed, and the
// cap between their loops (CGAL's constrained Delaunay triangulation); the innermost layer's band
// is the whole core. Layers must be closed (a printer needs solids). Crossings are those of the
// loops, so neighbouring bands share their boundary bit for bit.
Status export_section_print(const std::vector<SectionInput>& inputs, const float* plane_matrix,
                            const std::string& plane_name, const SectionPrintOptions& options,
                            SectionPrintReport& report, Progress* progress = nullptr);

}  // namespace strata

// Strata core: does a layer set meet the conditions under which the layer view is artifact-free?
//
// Per layer: closed (border edges), manifold (non-manifold edges and vertices), consistently and
// outward oriented, self-intersecting (pairs of triangles that cross, counted up to a bound and
// within a time budget). Per pair of consecutive layers (i, i + 1): do they intersect, and does
// layer i + 1 lie inside layer i. Consecutive pairs are enough: strict nesting is transitive.
//
// Nothing here fails on a bad mesh: a hole, a fold or an inverted layer is a *finding*, reported
// with counts (the renderer tolerates holes by its selection rule; the user decides). Only bad
// *input* (an index out of range) or a cancel is a failed Status.
//
// Topology is taken after welding vertices at bit-identical positions, as the print export and a
// slicer see the surface (Blender splits vertices at seams and sharp edges of imported meshes).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "strata/mesh.hpp"
#include "strata/progress.hpp"
#include "strata/status.hpp"

namespace strata {

enum class Orientation {
  unknown,  // not closed, not manifold, or inconsistently oriented: outward is undefined
  outward,  // normals point out of the enclosed volume (Blender's convention)
  inward,   // inside out: the layer view would see it as back faces
};

enum class Nesting {
  unknown,     // the outer layer is not a closed manifold mesh: inside is undefined
  inside,      // every part of the inner layer lies strictly inside the outer layer
  not_inside,  // the layers intersect, or some part of the inner layer lies outside
};

struct LayerValidation {
  std::size_t vertex_count = 0;  // after welding bit-identical positions
  std::size_t triangle_count = 0;
  std::size_t degenerate_triangles = 0;   // a repeated vertex or zero area (skipped by the tests below)
  std::size_t border_edges = 0;           // edges of exactly one triangle (holes)
  std::size_t non_manifold_edges = 0;     // edges of three or more triangles
  std::size_t non_manifold_vertices = 0;  // vertices whose triangles form more than one fan
  std::size_t inconsistent_edges = 0;     // manifold edges whose two triangles disagree on orientation
  std::size_t components = 0;             // connected pieces (through shared edges)
  bool closed = false;                    // no border edges (and at least one triangle)
  bool manifold = false;                  // no non-manifold edge or vertex
  Orientation orientation = Orientation::unknown;
  double volume = 0.0;                      // signed enclosed volume (scene units^3) when closed
  std::size_t self_intersections = 0;       // pairs of triangles that cross (not just share an edge/vertex)
  bool self_intersections_complete = true;  // false: the pair bound or the time budget stopped the count
  bool ok() const {
    return closed && manifold && orientation == Orientation::outward && self_intersections == 0 &&
           self_intersections_complete;
  }
};

struct PairValidation {
  std::size_t outer = 0, inner = 0;    // layer indices (inner = outer + 1)
  std::size_t intersections = 0;       // pairs of triangles (one of each layer) that touch or cross
  bool intersections_complete = true;  // false: stopped at the bound or the time budget
  Nesting nesting = Nesting::unknown;
  std::size_t components_outside = 0;  // pieces of the inner layer found outside the outer one
};

struct ValidationReport {
  std::vector<LayerValidation> layers;
  std::vector<PairValidation> pairs;  // (0, 1), (1, 2), ...
  bool ok() const;                    // every layer ok and every pair nested
};

struct ValidateOptions {
  std::size_t max_pairs = 10000;      // stop counting intersecting triangle pairs here (per layer / pair)
  double time_budget_seconds = 20.0;  // for each intersection count; the count is then marked incomplete
  unsigned threads = 0;               // layers (and pairs) validated in parallel; 0: one thread per core
};

// `layers`: `count` meshes, outermost first (layer 0 first), world space. Progress runs 0..1
// over the whole report; a cancel returns Status::cancelled().
Status validate_layers(const MeshView* layers, std::size_t count, const ValidateOptions& options, ValidationReport& out,
                       Progress* progress = nullptr);

// one layer only (closed, manifold, orientation, self-intersections)
Status validate_layer(const MeshView& mesh, const ValidateOptions& options, LayerValidation& out,
                      Progress* progress = nullptr);

// Nesting order for "Make Layers": `order_out` lists the meshes outermost first. A mesh's depth
// is the number of other *closed* meshes that contain it (a few of its vertices, by majority,
// tested with CGAL's Side_of_triangle_mesh); ties and open meshes fall back to bounding-box volume
// (largest first). `open_out` lists the meshes that are not closed manifold meshes: where it is not
// empty the order rests on bounding volumes for those, and the caller should warn.
Status nesting_order(const MeshView* meshes, std::size_t count, std::vector<std::size_t>& order_out,
                     std::vector<std::size_t>& open_out, Progress* progress = nullptr);

}  // namespace strata

// Strata core: measuring the strata. Per-vertex distances from one layer's surface to another's:
// the thickness of a layer over the next inner one, and the change of a surface between two
// epochs or surveys (CloudCompare's cloud-to-mesh distance, MeshLab's Hausdorff filter).
//
// Meshes are MeshViews in world space (scene units), triangles counter-clockwise seen from
// outside. The measured mesh's *vertices* are the query points (one value per vertex, so the
// add-on stores them as point attributes); the other mesh is the surface measured to, held in a
// CGAL AABB tree (closest point, first ray hit). Triangles of zero area in the surface are
// left out of the tree (their points lie on their neighbours' edges). Work is split over
// worker threads in chunks of vertices; values do not depend on the thread count.
//
// Values are float (the attribute type). A vertex whose normal ray leaves without hitting the
// surface gets NaN (and is counted); closest distances always exist.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "strata/mesh.hpp"
#include "strata/progress.hpp"
#include "strata/status.hpp"

namespace strata {

struct MeasureOptions {
  unsigned threads = 0;     // 0: one per hardware thread
  // names the measured mesh and the surface measured to in messages (e.g. "layer 'Paint'"); the
  // calls over several pairs take them from each MeasurePair
  std::string from_name = "mesh";
  std::string to_name = "reference";
};

struct ThicknessResult {
  std::size_t no_hit = 0;  // vertices whose inward normal ray hit nothing (NaN in along_normal)
};

// For each vertex v of `from` (vertex_count values in each output, both required):
//   closest[v]       unsigned distance to the nearest point of `to`'s surface
//   along_normal[v]  distance from v along the inward vertex normal (the angle-weighted normal of
//                    the triangles around v, vertices at bit-identical positions welded) to the
//                    first hit on `to`; NaN where the ray escapes or v has no normal
// Refuses non-finite positions and meshes without vertices (from) or without a triangle of
// non-zero area (to), naming the mesh. Returns Status::cancelled() when progress->cancel is set;
// the outputs are then incomplete.
Status measure_thickness(const MeshView& from, const MeshView& to, float* closest, float* along_normal,
                         ThicknessResult& result, const MeasureOptions& options = {}, Progress* progress = nullptr);

// For each vertex v of `mesh`: the signed distance to the nearest point of `reference`'s surface,
// negative inside (lost material where `reference` is the earlier survey). The side is that of the
// angle-weighted pseudo-normal of the closest feature (face, edge or vertex; Baerentzen & Aanaes
// 2005), so it is exact for a closed, outward-oriented reference and the sign of the local
// surface's outward side elsewhere. Same refusals as measure_thickness.
Status measure_change(const MeshView& mesh, const MeshView& reference, float* signed_distance,
                      const MeasureOptions& options = {}, Progress* progress = nullptr);

// One pair of a call that measures several: the measured mesh, the surface measured to, their
// names for messages and the outputs (vertex_count values of `from` each; along_normal for
// thickness only, ignored by change).
struct MeasurePair {
  MeshView from, to;
  std::string from_name = "mesh", to_name = "reference";
  float* values = nullptr;        // thickness: closest; change: signed_distance
  float* along_normal = nullptr;  // thickness: along_normal
  std::size_t no_hit = 0;         // out, thickness: NaNs in along_normal
};

// Both measures over several pairs in one call (a layer stack's pairs): the serial part of each
// pair (its surface's tree, its pseudo-normals, the measured mesh's vertex normals) runs side by
// side with the other pairs' over the worker pool, then all pairs' vertices in one parallel loop.
// Values are bit-identical to one call per pair and do not depend on the thread count. A failure
// names the first pair's mesh at fault, checked in pair order; nothing is measured then.
Status measure_thickness(MeasurePair* pairs, std::size_t pair_count, const MeasureOptions& options = {},
                         Progress* progress = nullptr);
Status measure_change(MeasurePair* pairs, std::size_t pair_count, const MeasureOptions& options = {},
                      Progress* progress = nullptr);

// The colour map coordinates of per-vertex values for the MEASURE shading: for each loop l,
// uv[2l] = the texel-centre coordinate of (value - lo) / (hi - lo) clamped to [0, 1] on a
// colour map `map_width` texels wide, uv[2l + 1] = 0.25 (the map's row 0); a NaN value (no
// measurement) gets v = 0.75, the map's row 1 (the "no value" colour). `loop_vertices[l]` is
// the vertex of loop l (all < vertex_count, checked by the caller); hi > lo.
void measure_map_uvs(const float* values, std::size_t vertex_count, const int32_t* loop_vertices,
                     std::size_t loop_count, float lo, float hi, int map_width, float* uv);

}  // namespace strata

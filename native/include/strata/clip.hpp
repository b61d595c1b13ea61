// Strata core: clipping a layer's mesh against oriented box windows (paper §3.3).
//
// A window is an oriented box given by its 4x4 world matrix, 16 floats row-major (the rows of
// a mathutils Matrix), mapping the cube [-1,1]^3 to the scene. Rotated, non-uniformly scaled
// (and even sheared) boxes are fine; the clip works in the window's local frame, against the
// six planes x, y, z = +-1.
//
// Rule (ARCHITECTURE.md §5): triangles wholly on the outer side of one plane are outside,
// triangles with every vertex inside every plane are inside (Cohen–Sutherland style outcodes);
// the others are split by 3D Sutherland–Hodgman keeping both the inside polygon and the outside
// pieces, then fan-triangulated. Every output triangle is entirely inside or entirely outside
// every window. A split point on an edge is computed from the edge's endpoints in canonical
// order (lower vertex id first) and shared by every triangle on that edge (keyed by edge +
// plane), so the output is indexed and exactly as watertight as the input.
//
// Vertices closer than a tolerance to a plane count as *on* it (both sides): such an edge is
// never split, so no sliver vertex appears next to an input vertex. A triangle lying in a
// window's face is inside that window.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "strata/limits.hpp"
#include "strata/mesh.hpp"
#include "strata/progress.hpp"
#include "strata/status.hpp"

namespace strata {


// a window ready for clipping: world <-> local affine maps, in double precision
struct ClipWindow {
  std::string name;
  double to_world[3][4]{};  // world = A * local + t (rows of the 3x4 part of the matrix)
  double to_local[3][4]{};  // local = A^-1 * (world - t)
  double half_extent[3]{};  // world-space half-extent along each box axis (|column j of A|)
};

// builds windows from row-major 4x4 matrices (count * 16 floats). Refuses a matrix with a
// non-finite value, a projective bottom row, or a (near-)zero scale / flat box, naming it by
// `names[i]` (or "window i" when names is shorter).
Status make_windows(const float* matrices, std::size_t count, const std::vector<std::string>& names,
                    std::vector<ClipWindow>& out);

// the window of layer `layer_index`: each half-extent shrunk by layer_index * inset (scene units,
// along each box axis, about the centre). Returns false when it shrinks to nothing (<= 0).
bool inset_window(const ClipWindow& window, int layer_index, double inset, ClipWindow& out);

// the clipped mesh: indexed positions (world space, input vertices first, then split points),
// per-corner attributes, per-triangle material and window mask
struct ClippedMesh {
  std::vector<float> positions;        // 3 per vertex
  std::vector<int32_t> tri_vertices;   // 3 per triangle
  std::vector<float> corner_uvs;       // 6 per triangle (empty when the input has no uvs)
  std::vector<float> corner_normals;   // 9 per triangle (empty when the input has no normals)
  std::vector<int32_t> tri_materials;  // 1 per triangle (0 when the input has none)
  std::vector<uint64_t> tri_windows;   // 1 per triangle: bit w set = inside window w

  std::size_t triangle_count() const { return tri_vertices.size() / 3; }
  std::size_t vertex_count() const { return positions.size() / 3; }
  bool inside(std::size_t t) const { return tri_windows[t] != 0; }
};

struct ClipStats {
  std::size_t triangles_in = 0;
  std::size_t triangles_out = 0;
  std::size_t inside_triangles = 0;
  std::size_t split_triangles = 0;  // input triangles that were cut by some plane
  std::size_t split_vertices = 0;   // new vertices made on edges
};

// clips `mesh` (world space; validated by the caller, finite positions) against `windows`.
// Progress goes from `progress_from` to `progress_to`; returns cancelled() on Esc.
Status clip_mesh(const MeshView& mesh, const std::vector<ClipWindow>& windows, ClippedMesh& out,
                 ClipStats& stats, Progress* progress = nullptr, double progress_from = 0.0,
                 double progress_to = 1.0);

// signed distance-like value of a world point to a window: max over axes of |local| - 1
// (<= 0 inside). Used by tests and reports.
double window_outside_measure(const ClipWindow& window, const float* world_point);

}  // namespace strata

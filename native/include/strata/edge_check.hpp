// Strata core: welding a triangle soup by exact position, and the edge check a slicer makes.
//
// Print files connect triangles only through coordinates (an STL has no indices), so
// watertightness is judged after welding vertices whose positions, scaled as the writers write
// them, are bit-equal. The print export checks its input and output this way
// (report.json's watertight before/after), and so do the tests of every writer.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace strata {

// edge counts of an indexed triangle mesh whose vertices are welded by exact position:
// open = edges used by one triangle, non_manifold = used by more than two, and
// misoriented = manifold edges whose two triangles traverse them in the same direction
struct EdgeCheck {
  std::size_t edges = 0;
  std::size_t open_edges = 0;
  std::size_t non_manifold_edges = 0;
  std::size_t misoriented_edges = 0;
  bool watertight() const { return open_edges == 0 && non_manifold_edges == 0; }
};
// welded id of every vertex: vertices whose scaled float positions are equal (as the writers
// write them) map to the lowest such index
std::vector<uint32_t> weld_vertices(const float* positions, std::size_t vertex_count, float scale = 1.0f);

EdgeCheck check_edges(const float* positions, std::size_t vertex_count, const int32_t* tri_vertices,
                      std::size_t triangle_count, float scale = 1.0f);

}  // namespace strata

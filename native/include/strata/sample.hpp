// Strata core: the generated sample artifacts (the main job's default data and the benchmarks').
//
// Meshes come out as Blender builds them: vertex positions, polygons as runs of loop vertex
// indices (face_sizes 3 or 4), per-loop UVs. They are closed, outward oriented (CCW seen from
// outside), and the layers of one artifact are strictly nested, so the layer view of a sample
// is free of artifacts by construction.
#pragma once

#include <cstdint>
#include <vector>

#include "strata/status.hpp"

namespace strata {

struct PolyMesh {
  std::vector<float> positions;     // 3 per vertex
  std::vector<int32_t> loop_vertices;  // vertex of each loop (corner), face after face
  std::vector<int32_t> face_sizes;  // corners per face (3 or 4)
  std::vector<float> loop_uvs;      // 2 per loop
  std::size_t triangle_count() const;  // after triangulating quads
};

// the painted vessel: layer 0 the painted surface, 1 a coating under it, 2 the clay core.
// `segments` around the axis, `rings` along the profile (>= 8 and >= 4).
Status sample_vessel_layer(int layer, int segments, int rings, PolyMesh& out);

// the paper's benchmark artifact "three material plates": nested rounded slabs, layer 0 outermost.
// detail 0/1/2 gives 15,510 / 62,040 / 248,160 triangles per plate, i.e. 46,530 / 186,120 /
// 744,480 for the three plates, the paper's three levels of detail.
Status sample_plate_layer(int layer, int detail, PolyMesh& out);

// a procedural base-colour (sRGB, black-figure pottery look, with wear) or tangent-space
// normal map (linear; incised band edges and pitting) for the vessel's UV layout.
// float32 RGBA, bottom row first, like Blender's Image.pixels.
enum class SampleTexture { base_color, normal };
Status sample_vessel_texture(SampleTexture kind, int width, int height, std::vector<float>& rgba);

}  // namespace strata

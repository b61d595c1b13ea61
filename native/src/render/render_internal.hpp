// Private pieces of the multi-layer renderer shared by its files (not a public header).
//
//   raster.cpp      transform, frustum clipping, triangle setup, binning into screen tiles
//   layer_pass.cpp  per-layer nearest fragments of one tile (the fast path)
//   abuffer.cpp     all fragments of one tile, counted, stored, sorted (the reference path)
//   alpha_blend.cpp plain alpha blending in submission order (the comparison mode)
//   material.cpp    textures decoded once, surface attributes at a fragment
//   resolve.cpp     the selection rule's weights and the composite of one pixel
//   render.cpp      input checks, threads over tiles, progress, results
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "lanes.hpp"
#include "large_buffer.hpp"
#include "strata/render.hpp"
#include "strata/shading.hpp"

namespace strata::render_internal {

constexpr int tile_size = 64;       // pixels per tile side
constexpr int subpixel_bits = 8;    // fixed-point window coordinates: 1/256 pixel
constexpr int subpixel_one = 1 << subpixel_bits;
constexpr std::size_t max_layer_triangles = 0xffffffffu;  // (a triangle's index in its layer is 32-bit)

// the hot loops are compiled three times where the compiler can: for AVX-512 (x86-64-v4), for
// AVX2 + FMA (x86-64-v3) and for the baseline (SSE2); the loader picks the clone the processor
// runs. What they call is inline, so all of it is in the clone's instruction set. (Not under
// the sanitizers, whose runtime does not resolve the clones.)
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_ADDRESS__)
#define STRATA_CPU_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define STRATA_CPU_CLONES
#endif

// a vertex after the transform: its clip-space position, which frustum planes it is outside,
// and, when it is inside all of them, its window position (computed once per vertex, so every
// triangle that shares it snaps it to the same point: the mesh stays watertight)
struct WindowVertex {
  int32_t x, y;  // fixed point (1/256 pixel), y up
  float z;       // window depth in [0, 1]
  float inv_w;   // 1 / clip w
};

struct ProjectedLayer {
  LargeBuffer<float> clip;            // x, y, z, w per vertex
  LargeBuffer<uint8_t> outcode;       // bit p: outside frustum plane p; no_window: no window position
  LargeBuffer<WindowVertex> window;   // valid where outcode is 0
};
constexpr uint8_t no_window = 1u << 6;  // inside the frustum, but at the eye point (or overflowing)
constexpr uint8_t sawn_off = 1u << 7;   // on the removed side of the section plane (clipped like a frustum plane)

// one screen-space triangle after clipping, counter-clockwise (front facing or swapped to be)
struct Setup {
  int32_t x[3], y[3];       // window position, fixed point (1/256 pixel), y up
  float z[3];               // window depth in [0, 1]
  float inv_w[3];           // 1 / clip w, for perspective-correct attributes
  float b1[3], b2[3];       // barycentric coordinates in the source triangle (clipping moves them)
  float inv_area;           // 1 / (twice the fixed-point area)
  float z_min;              // the nearest corner's depth
  int32_t px0, py0, px1, py1;  // pixel-centre bounding box, inclusive, inside the image
  uint32_t tri;             // source triangle index in its layer
  uint16_t layer;
  uint8_t front;            // 1 when the source triangle faces the camera
  int8_t bias[3];           // top-left fill rule: 0 for an edge that owns its pixels, -1 otherwise
  uint8_t clipped;          // 0 when b1, b2 are the source triangle's own corners (corner_b1, corner_b2)
};

// the bins of a run of source triangles (CSR: tile and facing -> items): tile t's front-facing
// items are tile_items[tile_start[2t] .. tile_start[2t + 1]), its back-facing ones follow up to
// tile_start[2t + 2], each run ascending (= submission order). The setups themselves are not
// kept: a tile builds each one from the shared window positions when it draws it (a setup is
// 108 bytes, its triangle's item 4, and the tiles then read vertices that neighbouring
// triangles share). Only triangles that cross the frustum keep theirs, made by clipping.
struct Chunk {
  std::size_t first = 0;              // submission number of its first source triangle
  std::size_t first_layer = 0;        // that triangle's layer
  std::size_t last_layer = 0;         // the layer of its last triangle
  std::vector<Setup> clipped;         // the pieces of its triangles that clipping made
  std::vector<uint32_t> tile_start;   // 2 tiles + 1
  std::vector<uint32_t> tile_items;   // (triangle - first) << 16 | (0, or 1 + its piece's index in `clipped`)
  std::vector<float> back_depth;      // per tile: the least corner depth of its back-facing items (+inf: none)
};
constexpr int item_triangle_shift = 16;  // a chunk holds at most 4096 triangles, clipped into at most 8 pieces each
constexpr uint32_t item_piece_mask = (1u << item_triangle_shift) - 1;

// the linear value of each byte of an 8-bit image, per channel: the sRGB decode of b / 255 for
// the colour channels of an sRGB image (computed by decode_texels, so the values are the ones a
// float copy of the same image decodes to), b / 255 for alpha and for linear images
struct ByteTables {
  float srgb[4][256];
  float linear[4][256];
};
void make_byte_tables(ByteTables& out);

// an RGBA image in linear values, as floats or as bytes: float texels are the caller's pixels
// when they are linear already, else a decoded copy shared by every material that uses the same
// image; bytes are the caller's 8-bit pixels, each turned into its linear float through `table`
// when sampled (no copy: a 4096 x 4096 image stays 64 MB, where a float copy is 256 MB)
struct Texture {
  const float* texels = nullptr;  // width * height * 4, bottom row first; null: no map or bytes
  const uint8_t* bytes = nullptr;  // width * height * 4, bottom row first, or null
  const float (*table)[256] = nullptr;  // with bytes: ByteTables::srgb or ::linear
  int width = 0, height = 0;
  int channel = 0;                // first channel read (single-channel maps)
  bool empty() const { return texels == nullptr && bytes == nullptr; }
  const void* data() const { return texels ? static_cast<const void*>(texels) : bytes; }
};

// sRGB images decoded once per render, shared between materials (keyed by pixel pointer)
struct DecodedImage {
  const float* source = nullptr;
  int width = 0, height = 0;
  LargeBuffer<float> linear;  // rgba, alpha kept (uninitialised until decode_texels)
  std::size_t texel_count() const { return std::size_t(width) * std::size_t(height); }
};

struct PreparedMaterial {
  Texture base_color, normal, roughness, metallic, occlusion;  // rgb, rgb, 1, 1, 1 channels read
  shading::Vec3 base_color_factor{0.8f, 0.8f, 0.8f};
  float normal_strength = 1, roughness_factor = 0.5f, metallic_factor = 0;
};

struct PreparedLayer {
  const LayerView* view = nullptr;
  std::vector<PreparedMaterial> materials;  // never empty (a default material when none given)
  float weight = 0;                         // the Rule's alpha
  bool highlight = false;
};

// everything a tile needs, read-only while tiles run
struct Scene {
  const RenderSettings* settings = nullptr;
  std::vector<PreparedLayer> layers;
  float clip_from_world[16];  // projection * view, row-major
  bool perspective = true;
  shading::Vec3 camera_position;  // perspective cameras
  shading::Vec3 camera_back;      // orthographic cameras: unit vector towards the viewer
  int width = 0, height = 0, tiles_x = 0, tiles_y = 0;
  std::vector<DecodedImage> decoded;  // sRGB float images of all materials, decoded to linear
  ByteTables byte_tables;             // how 8-bit images are sampled
  std::vector<ProjectedLayer> projected;  // per layer, per vertex
  std::vector<Chunk> chunks;      // in submission order: layer 0 first, triangles ascending
  std::vector<std::size_t> layer_end;  // submission number one past each layer's last triangle
  MemoryBudget* fragment_budget = nullptr;  // the A-buffer's fragment lists, all threads together
  // the section: the plane (unit normal, offset; removed where n.x + d > 0) and, for the caps'
  // view rays, the world point of each pixel's NDC (x, y, z) = world_from_ndc * (x, y, z, 1)
  bool section = false;
  double section_plane[4] = {0, 0, 1, 0};
  double world_from_clip[16] = {};
  std::vector<shading::Vec3> cap_tint;  // per layer: the colour its cap is lit with (linear)
};

// the section's signed distance of a world point (> 0: removed); one function, so every
// triangle that shares a vertex sees the same value
inline float section_distance(const Scene& scene, const float* p) {
  const double* q = scene.section_plane;
  return float(q[0] * p[0] + q[1] * p[1] + q[2] * p[2] + q[3]);
}

// a stored fragment of the A-buffer
struct Fragment {
  float depth;
  uint32_t tri;
  float b1, b2;
  uint16_t layer;
  uint8_t front;
};

// per-tile output buffers owned by one thread
struct TileTarget {
  int x0, y0, w, h;  // the tile's pixels in the image
};

// --- raster.cpp
// clip-space and window positions of layer vertices [first, first + count) into scene.projected
void transform_vertices(const Scene& scene, std::size_t layer, std::size_t first, std::size_t count,
                        ProjectedLayer& out);
// the chunk of source triangles [first, first + count) numbered over the layers in order: their
// bins, and the setups of those that cross the frustum
void build_chunk(const Scene& scene, std::size_t first, std::size_t count, Chunk& out);
// what binning needs of a triangle in window coordinates: twice its signed fixed-point area
// (positive: counter-clockwise, front facing) and its pixel-centre bounding box inside the image;
// false when it covers no pixel centre (degenerate after snapping, or between centres)
struct Bounds {
  int64_t area;
  int32_t px0, py0, px1, py1;  // inclusive
};
inline bool triangle_bounds(const Scene& scene, const WindowVertex& v0, const WindowVertex& v1, const WindowVertex& v2,
                            Bounds& b) {
  b.area = (int64_t(v1.x) - v0.x) * (int64_t(v2.y) - v0.y) - (int64_t(v2.x) - v0.x) * (int64_t(v1.y) - v0.y);
  if (b.area == 0) return false;
  // pixel centres at (i + 1/2) in fixed point: the first centre at or right of the minimum, the
  // last at or left of the maximum
  constexpr int32_t half = subpixel_one / 2;
  const int32_t min_x = std::min({v0.x, v1.x, v2.x}), max_x = std::max({v0.x, v1.x, v2.x});
  const int32_t min_y = std::min({v0.y, v1.y, v2.y}), max_y = std::max({v0.y, v1.y, v2.y});
  // (window positions are >= 0, so every numerator is positive and a shift is the division)
  b.px0 = std::max(0, (min_x - half + subpixel_one - 1) >> subpixel_bits);
  b.px1 = std::min(scene.width - 1, ((max_x - half + subpixel_one) >> subpixel_bits) - 1);
  b.py0 = std::max(0, (min_y - half + subpixel_one - 1) >> subpixel_bits);
  b.py1 = std::min(scene.height - 1, ((max_y - half + subpixel_one) >> subpixel_bits) - 1);
  return b.px0 <= b.px1 && b.py0 <= b.py1;
}
// the corners' positions in their source triangle when it is not clipped
inline constexpr float corner_b1[3] = {0, 1, 0}, corner_b2[3] = {0, 0, 1};
// the setup of the triangle v0 v1 v2 (window positions; b1, b2: the corners' positions in the
// source triangle: corner_b1, corner_b2 themselves when it is not clipped); false when it
// covers no pixel centre of the image
bool make_setup(const Scene& scene, const WindowVertex& v0, const WindowVertex& v1, const WindowVertex& v2,
                const float* b1, const float* b2, uint32_t tri, uint16_t layer, Setup& s);
// a chunk's item that is a whole source triangle (not a piece made by clipping): its layer,
// its index there and its corners' window positions
struct ItemTriangle {
  std::size_t layer, tri;
  const WindowVertex* corner[3];
};
inline ItemTriangle item_triangle(const Scene& scene, const Chunk& c, uint32_t item) {
  const std::size_t g = c.first + (item >> item_triangle_shift);
  ItemTriangle it;
  it.layer = c.first_layer;
  while (g >= scene.layer_end[it.layer]) ++it.layer;
  it.tri = g - (it.layer ? scene.layer_end[it.layer - 1] : 0);
  const MeshView& mesh = scene.layers[it.layer].view->mesh;
  const WindowVertex* window = scene.projected[it.layer].window.get();
  for (int k = 0; k < 3; ++k) it.corner[k] = &window[mesh.vertex(it.tri, k)];
  return it;
}
inline void make_item_setup(const Scene& scene, const ItemTriangle& it, Setup& s) {
  // (true: binning kept only triangles that cover a pixel centre)
  make_setup(scene, *it.corner[0], *it.corner[1], *it.corner[2], corner_b1, corner_b2, uint32_t(it.tri),
             uint16_t(it.layer), s);
}
// the setup of a chunk's item: a stored piece, or made in `scratch`
inline const Setup& item_setup(const Scene& scene, const Chunk& c, uint32_t item, Setup& scratch) {
  if (item & item_piece_mask) return c.clipped[(item & item_piece_mask) - 1];
  make_item_setup(scene, item_triangle(scene, c, item), scratch);
  return scratch;
}
// the triangles of all layers, numbered in submission order
std::size_t total_triangles(const Scene& scene);

// calls emit(px, py, depth, l0, l1, l2) for every covered pixel centre of `s` inside the tile
// [tx0, tx1] x [ty0, ty1] (inclusive), rows bottom-up, left to right; l are the screen-space
// barycentrics. Shared by every path, so all of them see bit-identical fragments.
template <class Emit>
inline void rasterize(const Setup& s, int tx0, int ty0, int tx1, int ty1, Emit&& emit) {
  const int x0 = s.px0 > tx0 ? s.px0 : tx0, x1 = s.px1 < tx1 ? s.px1 : tx1;
  const int y0 = s.py0 > ty0 ? s.py0 : ty0, y1 = s.py1 < ty1 ? s.py1 : ty1;
  if (x0 > x1 || y0 > y1) return;
  int64_t a[3], b[3], row[3];
  const int64_t cx = int64_t(x0) * subpixel_one + subpixel_one / 2;
  const int64_t cy = int64_t(y0) * subpixel_one + subpixel_one / 2;
  for (int e = 0; e < 3; ++e) {
    // edge opposite vertex e, from vertex (e+1)%3 to (e+2)%3: positive inside
    const int i = (e + 1) % 3, j = (e + 2) % 3;
    const int64_t dx = int64_t(s.x[j]) - s.x[i], dy = int64_t(s.y[j]) - s.y[i];
    a[e] = -dy;
    b[e] = dx;
    row[e] = dx * (cy - s.y[i]) - dy * (cx - s.x[i]) + s.bias[e];
  }
  for (int py = y0; py <= y1; ++py) {
    int64_t e0 = row[0], e1 = row[1], e2 = row[2];
    for (int px = x0; px <= x1; ++px) {
      if ((e0 | e1 | e2) >= 0) {
        const float l0 = float(e0 - s.bias[0]) * s.inv_area, l1 = float(e1 - s.bias[1]) * s.inv_area;
        const float l2 = 1.0f - l0 - l1;
        emit(px, py, l0 * s.z[0] + l1 * s.z[1] + l2 * s.z[2], l0, l1, l2);
      }
      e0 += a[0] * subpixel_one;
      e1 += a[1] * subpixel_one;
      e2 += a[2] * subpixel_one;
    }
    row[0] += b[0] * subpixel_one;
    row[1] += b[1] * subpixel_one;
    row[2] += b[2] * subpixel_one;
  }
}

// perspective-correct position of the fragment in its source triangle
inline void source_barycentrics(const Setup& s, float l0, float l1, float l2, float& b1, float& b2) {
  const float q0 = l0 * s.inv_w[0], q1 = l1 * s.inv_w[1], q2 = l2 * s.inv_w[2];
  const float inv = 1.0f / (q0 + q1 + q2);
  if (!s.clipped) {  // the corners are (0, 0), (1, 0), (0, 1) (or the last two swapped): exactly the sums below
    b1 = (s.b1[1] != 0.0f ? q1 : q2) * inv;
    b2 = (s.b1[1] != 0.0f ? q2 : q1) * inv;
    return;
  }
  b1 = (q0 * s.b1[0] + q1 * s.b1[1] + q2 * s.b1[2]) * inv;
  b2 = (q0 * s.b2[0] + q1 * s.b2[1] + q2 * s.b2[2]) * inv;
}

// fragments to shade as a structure of arrays (fragment i at index i of each): where in which
// source triangle, seen from which side, and where shade_fragments writes their colours (what
// the shading's lanes read and write, not copied field by field). The arrays are the caller's:
// its own, or the tile's planes themselves.
struct ShadeRequests {
  const uint32_t* tri = nullptr;
  const float *b1 = nullptr, *b2 = nullptr;  // the position in the source triangle
  const float* facing = nullptr;             // +1 seen from outside, -1 from inside; null: all from outside
  float* color[3] = {};                      // linear r, g, b
};

// the callers' own arrays for requests (resize), with the pixel each one is for
struct RequestStorage {
  std::vector<uint32_t> tri, pixel;
  std::vector<float> b1, b2, facing, color[3];
  void resize(std::size_t n, bool with_facing) {
    tri.resize(n);
    pixel.resize(n);
    b1.resize(n);
    b2.resize(n);
    facing.resize(with_facing ? n : 0);
    for (std::vector<float>& c : color) c.resize(n);
  }
  ShadeRequests view() {
    return {tri.data(), b1.data(), b2.data(), facing.empty() ? nullptr : facing.data(),
            {color[0].data(), color[1].data(), color[2].data()}};
  }
};

// --- material.cpp
// the distinct sRGB float images of the layers' materials, not decoded yet (decode_texels does
// it); 8-bit images are decoded through ByteTables as they are sampled
std::vector<DecodedImage> srgb_images(const std::vector<LayerView>& layers);
// decodes texels [first, first + count) of `image` into image.linear (sized by the caller)
void decode_texels(DecodedImage& image, std::size_t first, std::size_t count);
// the material's maps, pointing into `decoded` for sRGB images
void prepare_material(const MaterialView& view, const std::vector<DecodedImage>& decoded, const ByteTables& tables,
                      PreparedMaterial& out);
// the shaded colours (linear rgb, into requests.color) of fragments [first, first + count) of
// `requests`, all of layer `layer`: attributes and texels are gathered per fragment, then the
// lighting runs over batches in SIMD lanes
void shade_fragments(const Scene& scene, std::size_t layer, const ShadeRequests& requests, std::size_t first,
                     std::size_t count);

// per-thread memory reused from tile to tile
struct TileScratch {
  // layer-major planes of the tile's pixels (layer l's pixel p at l * pixels + p), each with a
  // group of lanes of padding after its end (the per-layer pass reads and writes whole groups)
  std::vector<float> depth;       // nearest depth (per-layer pass)
  std::vector<uint32_t> hit_tri;  // the layer's nearest fragment: its source triangle, and its
  std::vector<float> hit_b1;      // position there (valid where `front` is 1, and in the per-layer
  std::vector<float> hit_b2;      // pass where `depth` is finite)
  std::vector<int32_t> front;     // 1 where the layer is present (its nearest fragment faces us)
  std::vector<float> block_far;   // per-layer pass: farthest nearest depth of each 8 x 8 block, per layer
  std::vector<float> tile_far;    // per-layer pass: the farthest of the whole tile, per layer
  std::vector<uint32_t> counts;   // fragments per pixel
  std::vector<uint32_t> offsets;  // A-buffer prefix sums
  std::vector<Fragment> fragments;
  std::vector<float> accum;       // the tile's planes (tile_planes): resolve: weighted linear rgb and the
                                  // weights' sum; alpha blending: premultiplied rgb and alpha
  RequestStorage requests;
  std::vector<uint16_t> request_layers;  // alpha blending: the layer of each request
  // with a section: per pixel, the innermost layer whose nearest remaining fragment faces away
  // (it contains the cut point; -1: none), and the summed weights of every such layer
  std::vector<int32_t> cap_layer;
  std::vector<float> cap_weight;
};

// with a section, fills scratch.cap_layer / cap_weight from the per-layer nearest fragments:
// `back(l, p)` is true where layer l's nearest fragment at tile pixel p faces away. Layers of
// weight 0 take no part (the GPU view does not even draw them)
template <class Back>
inline void find_caps(const Scene& scene, std::size_t pixels, TileScratch& scratch, Back&& back) {
  scratch.cap_layer.assign(pixels, -1);
  scratch.cap_weight.assign(pixels, 0.0f);
  for (std::size_t l = 0; l < scene.layers.size(); ++l) {
    const float w = scene.layers[l].weight;
    if (!(w > 0.0f)) continue;
    for (std::size_t p = 0; p < pixels; ++p)
      if (back(l, p)) {
        scratch.cap_layer[p] = int32_t(l);  // ascending: the last is the innermost
        scratch.cap_weight[p] += w;
      }
  }
}

// sizes the nearest-fragment planes of `scratch` for `planes` planes of `pixels` (front zeroed)
inline void size_hit_planes(TileScratch& scratch, std::size_t planes, std::size_t pixels) {
  const std::size_t size = planes * pixels + group;  // a group of lanes may touch past the end
  scratch.hit_tri.resize(size);  // read only where written this tile
  scratch.hit_b1.resize(size);
  scratch.hit_b2.resize(size);
  scratch.front.assign(size, 0);
}

// --- resolve.cpp
// the composite of the present layers of every pixel of the tile (scratch.front and
// scratch.hit_*, layer-major): sRGB straight-alpha rgba into the result, (0, 0, 0, 0) where
// uncovered. Shades layer by layer, so each batch reads one layer's textures.
void resolve_tile(const Scene& scene, const TileTarget& r, TileScratch& scratch, RenderResult& out);
// four zeroed planes of `pixels` values in `storage` (r, g, b and the cover), row by row as the
// tile's pixels, each with the readable values past its end that write_tile's whole groups of
// lanes need
using TilePlanes = std::array<float*, 4>;
TilePlanes tile_planes(std::vector<float>& storage, std::size_t pixels);
// encodes the tile's pixels into the result: colour planes[c][p] / planes[3][p] (the cover) in
// sRGB, alpha the cover (cover_is_alpha) or 1; (0, 0, 0, 0) where the cover is not above 0
void write_tile(const Scene& scene, const TileTarget& r, const TilePlanes& planes, bool cover_is_alpha,
                RenderResult& out);

// --- layer_pass.cpp, abuffer.cpp, alpha_blend.cpp: one tile each, into the result
Status layer_pass_tile(const Scene& scene, int tile, TileScratch& scratch, RenderResult& out);
Status abuffer_tile(const Scene& scene, int tile, TileScratch& scratch, RenderResult& out);
Status alpha_blend_tile(const Scene& scene, int tile, TileScratch& scratch, RenderResult& out);
// diagnostics only (alpha blending fills them this way): nearest fragments, counts, front layer
Status nearest_diagnostics_tile(const Scene& scene, int tile, TileScratch& scratch, RenderResult& out);
// writes the tile's diagnostic maps from the nearest-fragment buffers in `scratch`
void write_nearest_diagnostics(const Scene& scene, const TileTarget& r, const TileScratch& scratch,
                               RenderResult& out);

// the tile's pixel rectangle
inline TileTarget tile_rect(const Scene& scene, int tile) {
  TileTarget t;
  t.x0 = (tile % scene.tiles_x) * tile_size;
  t.y0 = (tile / scene.tiles_x) * tile_size;
  t.w = scene.width - t.x0 < tile_size ? scene.width - t.x0 : tile_size;
  t.h = scene.height - t.y0 < tile_size ? scene.height - t.y0 : tile_size;
  return t;
}

// calls f(setup) for every setup binned into `tile`, in submission order (the two facing runs
// of each chunk merged)
template <class F>
inline void for_each_in_tile(const Scene& scene, int tile, F&& f) {
  for (const Chunk& c : scene.chunks) {
    if (c.tile_start.empty()) continue;
    const uint32_t* front = c.tile_items.data() + c.tile_start[2 * tile];
    const uint32_t* back = c.tile_items.data() + c.tile_start[2 * tile + 1];
    const uint32_t* const front_end = back;
    const uint32_t* const back_end = c.tile_items.data() + c.tile_start[2 * tile + 2];
    Setup scratch;
    while (front < front_end || back < back_end) {
      const bool take_front = back == back_end || (front < front_end && *front < *back);
      f(item_setup(scene, c, take_front ? *front++ : *back++, scratch));
    }
  }
}

// for every item of one facing binned into `tile`, in submission order: piece(setup) for a
// piece made by clipping (its stored setup), whole(triangle) for a whole source triangle (whose
// setup the caller makes if it needs one), of the chunks that wanted(chunk) accepts
template <class Wanted, class Piece, class Whole>
inline void for_each_item_in_tile_facing(const Scene& scene, int tile, bool front, Wanted&& wanted, Piece&& piece,
                                         Whole&& whole) {
  const int run = 2 * tile + (front ? 0 : 1);
  for (const Chunk& c : scene.chunks) {
    if (c.tile_start.empty() || c.tile_start[run] == c.tile_start[run + 1] || !wanted(c)) continue;
    for (uint32_t i = c.tile_start[run]; i < c.tile_start[run + 1]; ++i) {
      const uint32_t item = c.tile_items[i];
      if (item & item_piece_mask) piece(c.clipped[(item & item_piece_mask) - 1]);
      else whole(item_triangle(scene, c, item));
    }
  }
}

}  // namespace strata::render_internal

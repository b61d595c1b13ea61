// The fast path of the layer view: one depth-tested pass per layer into per-layer nearest
// fragment buffers of a tile (depth, facing, source triangle), then the shared resolve.
// Only each layer's nearest fragment matters (ARCHITECTURE.md §4), so no lists are kept.
#include <algorithm>
#include <limits>

#include "render_internal.hpp"

namespace strata::render_internal {

namespace {

// blocks of the tile whose farthest nearest depth decides whether a back face can be skipped
constexpr int block_size = 8;
constexpr int blocks_per_side = tile_size / block_size;

// a fragment's interpolated depth can fall below its corners' least by rounding: l2 = 1 - l0 -
// l1 may come out a few 1e-7 below 0, and the sum of three products rounds by a few 1e-7 more
// (depths are in [0, 1]), under 1e-6 in all. The margin is ten times that, and still far less
// than the depth between a layer's front and back sheets
constexpr float depth_rounding = 1e-5f;

// nearest fragment of every layer at every pixel of the tile (layer-major arrays). The order of
// the triangles does not matter: a fragment replaces the stored one when it is nearer, or as
// near and earlier in submission order (as the A-buffer's sort), so the result is one total order.
// That allows the front faces first and then the back faces, which a closed layer hides behind
// its front faces: a back face whose nearest corner is behind the farthest stored depth of every
// block it touches can fail no test but every one, so it is not rasterized at all.
void nearest_fragments(const Scene& scene, int tile, const TileTarget& r, bool count, TileScratch& scratch) {
  const std::size_t n = std::size_t(r.w) * r.h;
  const std::size_t k = scene.layers.size();
  scratch.depth.assign(k * n, std::numeric_limits<float>::infinity());
  scratch.hits.resize(k * n);  // read only where written this tile (where the depth is finite)
  scratch.front.assign(k * n, 0);
  if (count) scratch.counts.assign(n, 0);
  float* depth = scratch.depth.data();
  Hit* hits = scratch.hits.data();
  uint8_t* front = scratch.front.data();
  uint32_t* counts = scratch.counts.data();
  const int tx1 = r.x0 + r.w - 1, ty1 = r.y0 + r.h - 1;
  auto draw = [&](const Setup& s) {
    const std::size_t base = std::size_t(s.layer) * n;
    rasterize(s, r.x0, r.y0, tx1, ty1, [&](int px, int py, float z, float l0, float l1, float l2) {
      const std::size_t p = std::size_t(py - r.y0) * r.w + (px - r.x0);
      if (count) ++counts[p];
      const std::size_t i = base + p;
      if (z < depth[i] || (z == depth[i] && s.tri < hits[i].tri)) {
        depth[i] = z;
        hits[i].tri = s.tri;
        source_barycentrics(s, l0, l1, l2, hits[i].b1, hits[i].b2);
        front[i] = s.front;
      }
    });
  };
  if (count) {  // the diagnostics count every fragment: nothing may be skipped
    for_each_in_tile(scene, tile, draw);
    return;
  }
  for_each_in_tile_facing(scene, tile, true, draw);
  // the farthest stored depth of each block, per layer (infinite where a pixel has none)
  std::vector<float>& block_far = scratch.block_far;
  block_far.assign(k * blocks_per_side * blocks_per_side, 0.0f);
  for (std::size_t l = 0; l < k; ++l)
    for (int y = 0; y < r.h; ++y) {
      const float* row = depth + l * n + std::size_t(y) * r.w;
      float* far = block_far.data() + (l * blocks_per_side + std::size_t(y / block_size)) * blocks_per_side;
      int x = 0;
      for (; x + block_size <= r.w; x += block_size) {  // whole blocks: a loop the compiler vectorises
        float m = far[x / block_size];
        for (int i = 0; i < block_size; ++i) m = m > row[x + i] ? m : row[x + i];
        far[x / block_size] = m;
      }
      for (; x < r.w; ++x) far[x / block_size] = std::max(far[x / block_size], row[x]);
    }
  auto maybe_visible = [&](std::size_t layer, int px0, int py0, int px1, int py1, float z_min) {
    const int bx0 = (std::max(px0, r.x0) - r.x0) / block_size, bx1 = (std::min(px1, tx1) - r.x0) / block_size;
    const int by0 = (std::max(py0, r.y0) - r.y0) / block_size, by1 = (std::min(py1, ty1) - r.y0) / block_size;
    const float nearest = z_min - depth_rounding;
    const float* far = block_far.data() + layer * blocks_per_side * blocks_per_side;
    for (int by = by0; by <= by1; ++by)
      for (int bx = bx0; bx <= bx1; ++bx)
        if (!(nearest > far[by * blocks_per_side + bx])) return true;
    return false;
  };
  for_each_in_tile_facing(scene, tile, false, maybe_visible, draw);
}

}  // namespace

void write_nearest_diagnostics(const Scene& scene, const TileTarget& r, const TileScratch& scratch,
                               RenderResult& out) {
  const std::size_t n = std::size_t(r.w) * r.h;
  const std::size_t k = scene.layers.size();
  const std::size_t pixels = std::size_t(scene.width) * scene.height;
  for (int y = 0; y < r.h; ++y)
    for (int x = 0; x < r.w; ++x) {
      const std::size_t p = std::size_t(y) * r.w + x;
      const std::size_t o = std::size_t(r.y0 + y) * scene.width + (r.x0 + x);
      int32_t nearest = -1;
      float nearest_depth = std::numeric_limits<float>::infinity();
      for (std::size_t l = 0; l < k; ++l) {
        const float z = scratch.depth[l * n + p];
        out.layer_depth[l * pixels + o] = z <= 1.0f ? z : 1.0f;  // infinite: no fragment of the layer
        if (scratch.front[l * n + p] && z < nearest_depth) {
          nearest_depth = z;
          nearest = static_cast<int32_t>(l);
        }
      }
      out.front_layer[o] = nearest;
      out.fragment_count[o] = scratch.counts[p];
    }
}

Status layer_pass_tile(const Scene& scene, int tile, TileScratch& scratch, RenderResult& out) {
  const TileTarget r = tile_rect(scene, tile);
  const bool diagnostics = scene.settings->diagnostics;
  nearest_fragments(scene, tile, r, diagnostics, scratch);
  resolve_tile(scene, r, scratch, out);  // present = the nearest fragment faces us (scratch.front)
  if (diagnostics) write_nearest_diagnostics(scene, r, scratch, out);
  return {};
}

Status nearest_diagnostics_tile(const Scene& scene, int tile, TileScratch& scratch, RenderResult& out) {
  const TileTarget r = tile_rect(scene, tile);
  nearest_fragments(scene, tile, r, true, scratch);
  write_nearest_diagnostics(scene, r, scratch, out);
  return {};
}

}  // namespace strata::render_internal

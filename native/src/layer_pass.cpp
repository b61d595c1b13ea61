// The fast path of the layer view: one depth-tested pass per layer into per-layer nearest
// fragment buffers of a tile (depth, facing, source triangle), then the shared resolve.
// Only each layer's nearest fragment matters (ARCHITECTURE.md §4), so no lists are kept.
#include <limits>

#include "render_internal.hpp"

namespace strata::render_internal {

namespace {

// nearest fragment of every layer at every pixel of the tile (layer-major arrays)
void nearest_fragments(const Scene& scene, int tile, const TileTarget& r, bool count, TileScratch& scratch) {
  const std::size_t n = std::size_t(r.w) * r.h;
  const std::size_t k = scene.layers.size();
  scratch.depth.assign(k * n, std::numeric_limits<float>::infinity());
  scratch.hits.assign(k * n, Hit{});
  scratch.front.assign(k * n, 0);
  if (count) scratch.counts.assign(n, 0);
  float* depth = scratch.depth.data();
  Hit* hits = scratch.hits.data();
  uint8_t* front = scratch.front.data();
  uint32_t* counts = scratch.counts.data();
  const int tx1 = r.x0 + r.w - 1, ty1 = r.y0 + r.h - 1;
  for_each_in_tile(scene, tile, [&](const Setup& s) {
    const std::size_t base = std::size_t(s.layer) * n;
    rasterize(s, r.x0, r.y0, tx1, ty1, [&](int px, int py, float z, float l0, float l1, float l2) {
      const std::size_t p = std::size_t(py - r.y0) * r.w + (px - r.x0);
      if (count) ++counts[p];
      const std::size_t i = base + p;
      if (z < depth[i]) {  // strict: on equal depth the first submitted triangle stays
        depth[i] = z;
        hits[i].tri = s.tri;
        source_barycentrics(s, l0, l1, l2, hits[i].b1, hits[i].b2);
        front[i] = s.front;
      }
    });
  });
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
        out.layer_depth[l * pixels + o] = scratch.hits[l * n + p].tri == no_triangle ? 1.0f : z;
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

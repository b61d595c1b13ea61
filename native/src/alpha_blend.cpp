// The comparison mode (the paper's Figure 3): plain alpha blending of every fragment of every
// layer, both facings, in submission order (layer 0 first, triangles in order), with each
// layer's Rule weight as its opacity (or one opacity for all: RenderSettings::blend_opacity). No sorting, no selection: this is what the layer view
// improves on, and it is shaded per fragment, so it costs more with depth complexity.
#include "render_internal.hpp"

namespace strata::render_internal {

Status alpha_blend_tile(const Scene& scene, int tile, TileScratch& scratch, RenderResult& out) {
  const TileTarget r = tile_rect(scene, tile);
  const std::size_t n = std::size_t(r.w) * r.h;
  const int tx1 = r.x0 + r.w - 1, ty1 = r.y0 + r.h - 1;
  const TilePlanes accum = tile_planes(scratch.accum, n);  // premultiplied linear r, g, b, and alpha
  const float blend_opacity = scene.settings->blend_opacity;
  auto opacity_of = [&](std::size_t layer) { return blend_opacity >= 0.0f ? blend_opacity : scene.layers[layer].weight; };
  // fragments are collected in submission order (runs of one layer follow each other), shaded
  // in batches, then blended in that order; a bounded number at a time, so memory does not grow
  // with the tile's depth complexity
  std::vector<ShadeRequest>& requests = scratch.requests;
  std::vector<uint16_t>& layers = scratch.request_layers;
  requests.clear();
  layers.clear();
  auto blend = [&] {
    scratch.colors.resize(requests.size());
    for (std::size_t first = 0; first < requests.size();) {
      std::size_t end = first + 1;
      while (end < requests.size() && layers[end] == layers[first]) ++end;
      shade_fragments(scene, layers[first], requests.data() + first, end - first, scratch.colors.data() + first);
      first = end;
    }
    for (std::size_t i = 0; i < requests.size(); ++i) {
      const float a = opacity_of(layers[i]);
      const shading::Vec3 c = scratch.colors[i];
      const std::size_t p = requests[i].pixel;
      // "over": the later fragment on top
      accum[0][p] = c.x * a + accum[0][p] * (1.0f - a);
      accum[1][p] = c.y * a + accum[1][p] * (1.0f - a);
      accum[2][p] = c.z * a + accum[2][p] * (1.0f - a);
      accum[3][p] = a + accum[3][p] * (1.0f - a);
    }
    requests.clear();
    layers.clear();
  };
  constexpr std::size_t max_pending = std::size_t(1) << 16;
  for_each_in_tile(scene, tile, [&](const Setup& s) {
    if (opacity_of(s.layer) <= 0.0f) return;
    rasterize(s, r.x0, r.y0, tx1, ty1, [&](int px, int py, float, float l0, float l1, float l2) {
      ShadeRequest q{s.tri, 0, 0, uint32_t(std::size_t(py - r.y0) * r.w + (px - r.x0)), s.front != 0};
      source_barycentrics(s, l0, l1, l2, q.b1, q.b2);
      requests.push_back(q);
      layers.push_back(s.layer);
      if (requests.size() == max_pending) blend();
    });
  });
  blend();
  write_tile(scene, r, accum, true, out);  // straight alpha: the colour over the alpha
  if (scene.settings->diagnostics) nearest_diagnostics_tile(scene, tile, scratch, out);
  return {};
}

}  // namespace strata::render_internal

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
  constexpr std::size_t max_pending = std::size_t(1) << 16;
  RequestStorage& requests = scratch.requests;
  std::vector<uint16_t>& layers = scratch.request_layers;
  requests.resize(max_pending, true);
  layers.resize(max_pending);
  std::size_t pending = 0;
  auto blend = [&] {
    for (std::size_t first = 0; first < pending;) {
      std::size_t end = first + 1;
      while (end < pending && layers[end] == layers[first]) ++end;
      shade_fragments(scene, layers[first], requests.view(), first, end - first);
      first = end;
    }
    const float *red = requests.color[0].data(), *green = requests.color[1].data(), *blue = requests.color[2].data();
    for (std::size_t i = 0; i < pending; ++i) {
      const float a = opacity_of(layers[i]);
      const std::size_t p = requests.pixel[i];
      // "over": the later fragment on top
      accum[0][p] = red[i] * a + accum[0][p] * (1.0f - a);
      accum[1][p] = green[i] * a + accum[1][p] * (1.0f - a);
      accum[2][p] = blue[i] * a + accum[2][p] * (1.0f - a);
      accum[3][p] = a + accum[3][p] * (1.0f - a);
    }
    pending = 0;
  };
  for_each_in_tile(scene, tile, [&](const Setup& s) {
    if (opacity_of(s.layer) <= 0.0f) return;
    rasterize(s, r.x0, r.y0, tx1, ty1, [&](int px, int py, float, float l0, float l1, float l2) {
      requests.tri[pending] = s.tri;
      source_barycentrics(s, l0, l1, l2, requests.b1[pending], requests.b2[pending]);
      requests.pixel[pending] = uint32_t(std::size_t(py - r.y0) * r.w + (px - r.x0));
      requests.facing[pending] = s.front ? 1.0f : -1.0f;
      layers[pending] = s.layer;
      if (++pending == max_pending) blend();
    });
  });
  blend();
  write_tile(scene, r, accum, true, out);  // straight alpha: the colour over the alpha
  if (scene.settings->diagnostics) nearest_diagnostics_tile(scene, tile, scratch, out);
  return {};
}

}  // namespace strata::render_internal

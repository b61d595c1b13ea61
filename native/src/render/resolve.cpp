// The resolve of the layer view (ARCHITECTURE.md §4, Rule weights): the present layers of a
// pixel, weighted by d / v_alpha and renormalized so the weights present sum to 1, composited
// in linear rgb and encoded to sRGB. Both render paths end here.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "lanes.hpp"
#include "render_internal.hpp"

namespace strata {

float layer_weight(bool highlighted, std::size_t d, std::size_t k, float v_alpha) {
  if (k == 0) return 0.0f;
  if (d == 0 || d >= k) return 1.0f / float(k);  // nothing (or everything) highlighted: equal weights
  return highlighted ? v_alpha / float(d) : (1.0f - v_alpha) / float(k - d);
}

namespace render_internal {

TilePlanes tile_planes(std::vector<float>& storage, std::size_t pixels) {
  const std::size_t plane = pixels + group;  // a row's last group of lanes may read past the tile
  storage.resize(plane * 4);
  std::fill(storage.begin(), storage.end(), 0.0f);  // (with the value in sight: a memset)
  return {storage.data(), storage.data() + plane, storage.data() + 2 * plane, storage.data() + 3 * plane};
}

STRATA_CPU_CLONES void write_tile(const Scene& scene, const TileTarget& r, const TilePlanes& planes, bool cover_is_alpha,
                                  RenderResult& out) {
  const Float8 zero{}, one = zero + 1.0f;
  for (int y = 0; y < r.h; ++y) {
    float* row = out.rgba.data() + (std::size_t(r.y0 + y) * scene.width + r.x0) * 4;
    for (int x = 0; x < r.w; x += int(group)) {
      const std::size_t p = std::size_t(y) * r.w + std::size_t(x);
      const Float8 weight = load8(planes[3] + p);
      const Int8 covered = weight > 0.0f;  // also false for NaN
      const Float8 inv = covered ? one / weight : zero;
      Float8 channel[4];
      for (int c = 0; c < 3; ++c) channel[c] = encode_srgb(load8(planes[c] + p) * inv);
      channel[3] = covered ? (cover_is_alpha ? weight : one) : zero;
      Float4 quad[8];
      channels_to_quads(channel, quad);
      const int lanes = std::min(int(group), r.w - x);
      for (int i = 0; i < lanes; ++i) std::memcpy(row + (std::size_t(x) + i) * 4, &quad[i], sizeof quad[i]);
    }
  }
}

namespace {

// the section's caps (docs/section.md): a layer whose nearest remaining fragment faces away
// contains the point P where the pixel's view ray meets the plane, so it is present there with
// the cap's colour instead of absent: the tint of the innermost such layer, lit as a flat
// surface at P (the plane's normal, turned to the viewer). Keep in sync with
// shaders/strata_resolve_frag.glsl.
void add_caps(const Scene& scene, const TileTarget& r, const TileScratch& scratch, const TilePlanes& planes) {
  const double* m = scene.world_from_clip;
  auto world = [&](double x, double y, double z) {  // the world point of NDC (x, y, z)
    double h[4];
    for (int i = 0; i < 4; ++i) h[i] = m[i * 4] * x + m[i * 4 + 1] * y + m[i * 4 + 2] * z + m[i * 4 + 3];
    return shading::Vec3{float(h[0] / h[3]), float(h[1] / h[3]), float(h[2] / h[3])};
  };
  const shading::Vec3 normal{float(scene.section_plane[0]), float(scene.section_plane[1]), float(scene.section_plane[2])};
  for (int y = 0; y < r.h; ++y)
    for (int x = 0; x < r.w; ++x) {
      const std::size_t p = std::size_t(y) * r.w + std::size_t(x);
      const int32_t layer = scratch.cap_layer[p];
      const float w = scratch.cap_weight[p];
      if (layer < 0 || !(w > 0.0f)) continue;
      const double nx = 2.0 * (r.x0 + x + 0.5) / scene.width - 1.0, ny = 2.0 * (r.y0 + y + 0.5) / scene.height - 1.0;
      const shading::Vec3 to_viewer = shading::normalize(world(nx, ny, -1.0) - world(nx, ny, 1.0));
      const shading::Vec3 n = shading::dot(normal, to_viewer) < 0.0f ? normal * -1.0f : normal;
      const shading::Vec3 color = scene.cap_tint[std::size_t(layer)] * shading::diffuse_lighting(n, to_viewer, 1.0f);
      planes[0][p] += color.x * w;
      planes[1][p] += color.y * w;
      planes[2][p] += color.z * w;
      planes[3][p] += w;
    }
}

}  // namespace

void resolve_tile(const Scene& scene, const TileTarget& r, TileScratch& scratch, RenderResult& out) {
  const std::size_t n = std::size_t(r.w) * r.h;
  const TilePlanes planes = tile_planes(scratch.accum, n);  // weighted rgb, and the weights' sum
  float* weight_sum = planes[3];
  RequestStorage& storage = scratch.requests;
  storage.resize(n, false);  // the present layers' fragments all face us
  // layer by layer in ascending order, so every pixel sums its layers in the same order
  for (std::size_t l = 0; l < scene.layers.size(); ++l) {
    const float w = scene.layers[l].weight;
    if (w <= 0.0f) continue;  // weight 0 (v_alpha = 1, not highlighted): not shaded at all
    const int32_t* present = scratch.front.data() + l * n;
    const uint32_t* tri = scratch.hit_tri.data() + l * n;
    const float *b1 = scratch.hit_b1.data() + l * n, *b2 = scratch.hit_b2.data() + l * n;
    std::size_t count = 0;
    for (std::size_t p = 0; p < n; ++p) {  // (vectorises)
      weight_sum[p] += present[p] ? w : 0.0f;
      count += std::size_t(present[p]);
    }
    ShadeRequests requests = storage.view();
    const uint32_t* pixel = storage.pixel.data();
    // present at every pixel (inside a layer's silhouette, the common case): fragment i is pixel
    // i, so the shading reads the planes themselves and the colours add in vector loops
    const bool everywhere = count == n;
    if (everywhere) {
      requests.tri = tri;
      requests.b1 = b1;
      requests.b2 = b2;
    } else {
      uint32_t* request_tri = storage.tri.data();
      uint32_t* request_pixel = storage.pixel.data();
      float *request_b1 = storage.b1.data(), *request_b2 = storage.b2.data();
      count = 0;
      for (std::size_t p = 0; p < n; ++p) {  // written at every pixel, kept where present: no branch
        request_tri[count] = tri[p];
        request_b1[count] = b1[p];
        request_b2[count] = b2[p];
        request_pixel[count] = uint32_t(p);
        count += std::size_t(present[p]);
      }
    }
    shade_fragments(scene, l, requests, 0, count);
    for (int c = 0; c < 3; ++c) {
      float* plane = planes[std::size_t(c)];
      const float* color = requests.color[c];
      if (everywhere)
        for (std::size_t i = 0; i < n; ++i) plane[i] += color[i] * w;
      else
        for (std::size_t i = 0; i < count; ++i) plane[pixel[i]] += color[i] * w;
    }
  }
  if (scene.section) add_caps(scene, r, scratch, planes);
  write_tile(scene, r, planes, false, out);
}

}  // namespace render_internal
}  // namespace strata

// Triangle setup for the multi-layer renderer: clip-space transform, frustum clipping
// (Sutherland-Hodgman in homogeneous coordinates, so nothing behind the camera wraps around),
// snapping to fixed point, facing, the top-left fill rule and binning into screen tiles.
#include <algorithm>
#include <cmath>
#include <limits>

#include "render_internal.hpp"

namespace strata::render_internal {
namespace {

struct ClipVertex {
  float c[4];       // clip x, y, z, w
  float b1, b2;     // position in the source triangle
};

// signed distance to frustum plane p (inside >= 0): w + x, w - x, w + y, w - y, w + z, w - z
inline float plane_distance(const ClipVertex& v, int p) {
  const float s = (p & 1) ? -1.0f : 1.0f;
  return v.c[3] + s * v.c[p >> 1];
}

inline unsigned outcode(const float* c) {
  unsigned code = 0;
  for (int p = 0; p < 6; ++p) {
    const float s = (p & 1) ? -1.0f : 1.0f;
    if (!(c[3] + s * c[p >> 1] >= 0.0f)) code |= 1u << p;  // NaN counts as outside
  }
  return code;
}

// canonical order (inside vertex first): an edge shared by two triangles splits at one point
inline ClipVertex intersect(const ClipVertex& inside, const ClipVertex& outside, float d_in, float d_out) {
  const float t = d_in / (d_in - d_out);
  ClipVertex r;
  for (int i = 0; i < 4; ++i) r.c[i] = inside.c[i] + t * (outside.c[i] - inside.c[i]);
  r.b1 = inside.b1 + t * (outside.b1 - inside.b1);
  r.b2 = inside.b2 + t * (outside.b2 - inside.b2);
  return r;
}

// clips the triangle `poly` against the planes in `planes`: first the section's (sawn_off,
// `kept` the corners' distances on its kept side, >= 0 kept), then the frustum's; returns the
// vertex count (0: gone)
int clip_polygon(ClipVertex* poly, int n, unsigned planes, const float* kept) {
  ClipVertex tmp[12];
  if (planes & sawn_off) {  // in world space, before any other plane: the corners' own distances
    int m = 0;
    for (int i = 0; i < n; ++i) {
      const int j = (i + 1) % n;
      const float da = kept[i], db = kept[j];
      const bool ain = da >= 0, bin = db >= 0;
      if (ain) tmp[m++] = poly[i];
      if (ain != bin) tmp[m++] = ain ? intersect(poly[i], poly[j], da, db) : intersect(poly[j], poly[i], db, da);
    }
    n = m;
    std::copy(tmp, tmp + n, poly);
  }
  for (int p = 0; p < 6 && n > 0; ++p) {
    if (!(planes & (1u << p))) continue;
    int m = 0;
    for (int i = 0; i < n; ++i) {
      const ClipVertex& a = poly[i];
      const ClipVertex& b = poly[(i + 1) % n];
      const float da = plane_distance(a, p), db = plane_distance(b, p);
      const bool ain = da >= 0, bin = db >= 0;
      if (ain) tmp[m++] = a;
      if (ain != bin) tmp[m++] = ain ? intersect(a, b, da, db) : intersect(b, a, db, da);
    }
    n = m;
    std::copy(tmp, tmp + n, poly);
  }
  return n;
}

// the window position of a clip-space point; false where it has none (the eye point itself, or a
// finite input that overflows to inf - inf, e.g. a camera with huge entries: such a vertex has
// no place in the image, and a NaN depth would break the depth sort's ordering)
inline bool to_window(const Scene& scene, const float* c, WindowVertex& out) {
  const float w = c[3];
  if (!(w > 1e-30f)) return false;
  const float w_scale = float(scene.width) * 0.5f * subpixel_one;
  const float h_scale = float(scene.height) * 0.5f * subpixel_one;
  const float max_x = float(scene.width) * subpixel_one, max_y = float(scene.height) * subpixel_one;
  const float inv = 1.0f / w;
  // clipping keeps x, y inside the frustum up to rounding: clamp, then round to fixed point
  const float x = std::min(std::max((c[0] * inv + 1.0f) * w_scale, 0.0f), max_x);
  const float y = std::min(std::max((c[1] * inv + 1.0f) * h_scale, 0.0f), max_y);
  const float depth = c[2] * inv;
  if (std::isnan(x) || std::isnan(y) || std::isnan(depth)) return false;
  out.x = static_cast<int32_t>(x + 0.5f);
  out.y = static_cast<int32_t>(y + 0.5f);
  out.z = std::min(std::max(depth * 0.5f + 0.5f, 0.0f), 1.0f);
  out.inv_w = inv;
  return true;
}

}  // namespace

bool make_setup(const Scene& scene, const WindowVertex& v0, const WindowVertex& v1, const WindowVertex& v2,
                const float* b1, const float* b2, uint32_t tri, uint16_t layer, Setup& s) {
  Bounds bounds;
  if (!triangle_bounds(scene, v0, v1, v2, bounds)) return false;
  const WindowVertex* v[3] = {&v0, &v1, &v2};
  int order[3] = {0, 1, 2};
  if (bounds.area < 0) std::swap(order[1], order[2]);  // counter-clockwise; the facing is kept in `front`
  for (int i = 0; i < 3; ++i) {
    const WindowVertex& w = *v[order[i]];
    s.x[i] = w.x;
    s.y[i] = w.y;
    s.z[i] = w.z;
    s.inv_w[i] = w.inv_w;
    s.b1[i] = b1[order[i]];
    s.b2[i] = b2[order[i]];
  }
  s.front = bounds.area > 0 ? 1 : 0;
  s.px0 = bounds.px0;
  s.px1 = bounds.px1;
  s.py0 = bounds.py0;
  s.py1 = bounds.py1;
  s.inv_area = float(1.0 / double(bounds.area < 0 ? -bounds.area : bounds.area));
  for (int e = 0; e < 3; ++e) {
    const int i = (e + 1) % 3, j = (e + 2) % 3;
    const int64_t dx = int64_t(s.x[j]) - s.x[i], dy = int64_t(s.y[j]) - s.y[i];
    // top-left rule in y-up window coordinates: left edges run down, top edges run right to left
    const bool owns = dy < 0 || (dy == 0 && dx < 0);
    s.bias[e] = owns ? 0 : -1;
  }
  s.z_min = std::min({s.z[0], s.z[1], s.z[2]});
  s.tri = tri;
  s.layer = layer;
  s.clipped = !(b1 == corner_b1 && b2 == corner_b2);
  return true;
}

std::size_t total_triangles(const Scene& scene) {
  std::size_t n = 0;
  for (const PreparedLayer& l : scene.layers) n += l.view->mesh.triangle_count;
  return n;
}

void transform_vertices(const Scene& scene, std::size_t layer, std::size_t first, std::size_t count,
                        ProjectedLayer& out) {
  const MeshView& mesh = scene.layers[layer].view->mesh;
  const float* m = scene.clip_from_world;
  for (std::size_t v = first; v < first + count; ++v) {
    const float* p = mesh.position(v);
    float* c = out.clip.get() + v * 4;
    for (int r = 0; r < 4; ++r) c[r] = m[r * 4 + 0] * p[0] + m[r * 4 + 1] * p[1] + m[r * 4 + 2] * p[2] + m[r * 4 + 3];
    uint8_t code = static_cast<uint8_t>(outcode(c));
    if (code == 0 && !to_window(scene, c, out.window[v])) code = no_window;
    if (scene.section && !(section_distance(scene, p) <= 0.0f)) code |= sawn_off;  // (on the plane: kept)
    out.outcode[v] = code;
  }
}

void build_chunk(const Scene& scene, std::size_t first, std::size_t count, Chunk& out) {
  out.first = first;
  out.clipped.clear();
  // each item with its tiles and facing, for the two passes of the counting sort below
  struct Binned {
    uint32_t item;
    float z_min;                  // its nearest corner's depth
    uint16_t tx0, ty0, tx1, ty1;  // tiles, inclusive
    uint8_t back;
  };
  thread_local std::vector<Binned> binned;
  binned.clear();
  auto bin = [&](uint32_t item, int32_t px0, int32_t py0, int32_t px1, int32_t py1, float z_min, bool front) {
    // pixel coordinates are >= 0: unsigned division is a shift
    binned.push_back(Binned{item, z_min, uint16_t(unsigned(px0) / tile_size), uint16_t(unsigned(py0) / tile_size),
                            uint16_t(unsigned(px1) / tile_size), uint16_t(unsigned(py1) / tile_size),
                            uint8_t(front ? 0 : 1)});
  };
  std::size_t layer_begin = 0;
  out.first_layer = scene.layers.size();
  for (std::size_t l = 0; l < scene.layers.size(); ++l) {
    const MeshView& mesh = scene.layers[l].view->mesh;
    const ProjectedLayer& projected = scene.projected[l];
    const std::size_t layer_end = layer_begin + mesh.triangle_count;
    const std::size_t lo = std::max(first, layer_begin), hi = std::min(first + count, layer_end);
    if (lo < hi && out.first_layer == scene.layers.size()) out.first_layer = l;
    if (lo < hi) out.last_layer = l;
    for (std::size_t g = lo; g < hi; ++g) {
      const std::size_t t = g - layer_begin;
      const uint32_t item = uint32_t(g - first) << item_triangle_shift;
      const std::size_t corner[3] = {mesh.vertex(t, 0), mesh.vertex(t, 1), mesh.vertex(t, 2)};
      const unsigned codes[3] = {projected.outcode[corner[0]], projected.outcode[corner[1]], projected.outcode[corner[2]]};
      if (codes[0] & codes[1] & codes[2] & ~unsigned(no_window)) continue;  // outside one plane: not visible
      const unsigned crossing = codes[0] | codes[1] | codes[2];
      if (!crossing) {  // inside the frustum: the tiles make its setup from the window positions
        const WindowVertex &v0 = projected.window[corner[0]], &v1 = projected.window[corner[1]], &v2 = projected.window[corner[2]];
        Bounds b;
        if (triangle_bounds(scene, v0, v1, v2, b)) bin(item, b.px0, b.py0, b.px1, b.py1, std::min({v0.z, v1.z, v2.z}), b.area > 0);
        continue;
      }
      ClipVertex poly[12];
      for (int c = 0; c < 3; ++c) {
        const float* cp = projected.clip.get() + corner[c] * 4;
        std::copy(cp, cp + 4, poly[c].c);
        poly[c].b1 = corner_b1[c];
        poly[c].b2 = corner_b2[c];
      }
      float kept[3] = {0, 0, 0};
      if (crossing & sawn_off)
        for (int c = 0; c < 3; ++c) kept[c] = -section_distance(scene, mesh.position(corner[c]));
      const int n = clip_polygon(poly, 3, crossing, kept);
      // (a corner at the eye point, no_window, stays through clipping and has no position: the
      // pieces of the fan that use it draw nothing, the others draw)
      WindowVertex window[12];
      bool placed[12];
      for (int i = 0; i < n; ++i) placed[i] = to_window(scene, poly[i].c, window[i]);
      for (int i = 1; i + 1 < n; ++i) {
        if (!(placed[0] && placed[i] && placed[i + 1])) continue;
        const float b1[3] = {poly[0].b1, poly[i].b1, poly[i + 1].b1}, b2[3] = {poly[0].b2, poly[i].b2, poly[i + 1].b2};
        Setup s;
        if (!make_setup(scene, window[0], window[i], window[i + 1], b1, b2, uint32_t(t), uint16_t(l), s)) continue;
        out.clipped.push_back(s);
        bin(item | uint32_t(out.clipped.size()), s.px0, s.py0, s.px1, s.py1, s.z_min, s.front);
      }
    }
    layer_begin = layer_end;
  }
  // bins: counting sort of the items by (tile, facing), ascending within a bin
  const int tiles = scene.tiles_x * scene.tiles_y;
  const unsigned tiles_x = unsigned(scene.tiles_x);
  auto for_each_bin = [&](const Binned& b, auto&& f) {
    if (b.tx0 == b.tx1 && b.ty0 == b.ty1) {  // most triangles lie in one tile
      f(2 * (unsigned(b.ty0) * tiles_x + b.tx0) + b.back);
      return;
    }
    for (unsigned ty = b.ty0; ty <= b.ty1; ++ty)
      for (unsigned tx = b.tx0; tx <= b.tx1; ++tx) f(2 * (ty * tiles_x + tx) + b.back);
  };
  out.tile_start.assign(2 * std::size_t(tiles) + 1, 0);
  out.back_depth.assign(std::size_t(tiles), std::numeric_limits<float>::infinity());
  for (const Binned& b : binned)
    for_each_bin(b, [&](unsigned slot) {
      ++out.tile_start[slot + 1];
      if (b.back) out.back_depth[slot / 2] = std::min(out.back_depth[slot / 2], b.z_min);
    });
  for (int b = 0; b < 2 * tiles; ++b) out.tile_start[b + 1] += out.tile_start[b];
  out.tile_items.resize(out.tile_start[2 * tiles]);
  std::vector<uint32_t> fill(out.tile_start.begin(), out.tile_start.end() - 1);
  for (const Binned& b : binned) for_each_bin(b, [&](unsigned slot) { out.tile_items[fill[slot]++] = b.item; });
}

}  // namespace strata::render_internal

// The fast path of the layer view: one depth-tested pass per layer into per-layer nearest
// fragment planes of a tile (depth, source triangle and position there, facing), then the
// shared resolve.
// Only each layer's nearest fragment matters (ARCHITECTURE.md §4), so no lists are kept.
#include <algorithm>
#include <limits>

#include "lanes.hpp"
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

// the lanes' numbers: a group's pixels are these columns right of its first
const Int8 lane_index = {0, 1, 2, 3, 4, 5, 6, 7};

// the tile's nearest-fragment planes (layer-major: depth, triangle, position, facing)
struct NearestPlanes {
  float* depth;
  uint32_t* tri;
  float *b1, *b2;
  int32_t* front;
};

// the depth test of one fragment: kept when nearer than the stored one, or as near and earlier
// in submission order (as the A-buffer's sort), so the result is one total order
inline void test_fragment(const Setup& s, const NearestPlanes& planes, std::size_t i, float z, float l0, float l1, float l2) {
  if (z < planes.depth[i] || (z == planes.depth[i] && s.tri < planes.tri[i])) {
    planes.depth[i] = z;
    planes.tri[i] = s.tri;
    source_barycentrics(s, l0, l1, l2, planes.b1[i], planes.b2[i]);
    planes.front[i] = s.front;
  }
}

// a whole triangle less than 64 pixels wide and high (all but the largest): every edge value at
// the pixel centres of its bounding box, and of the 7 lanes past its right end, is below
// 2 W H + 2^11 H < 2^31 in magnitude (W, H < 2^14 its fixed-point extent), so 32-bit lanes hold
// them exactly
constexpr int32_t max_lane_extent = 1 << 14;

// the same test for every fragment in the tile of the whole triangle `it` (`b` its bounds), 8
// pixels of a row at a time; false (and nothing done) when the triangle is too large for that.
// It computes what make_setup and rasterize do, with the same integer edge values and float
// operations in the same order, so every fragment, its depth and its position are bit for bit
// theirs (the file is compiled without contracting a * b + c).
inline bool test_triangle_in_lanes(const ItemTriangle& it, const Bounds& b, const NearestPlanes& planes,
                                   const TileTarget& r) {
  const bool swapped = b.area < 0;  // made counter-clockwise, as make_setup does
  const WindowVertex* v[3] = {it.corner[0], swapped ? it.corner[2] : it.corner[1], swapped ? it.corner[1] : it.corner[2]};
  const int32_t x[3] = {v[0]->x, v[1]->x, v[2]->x}, y[3] = {v[0]->y, v[1]->y, v[2]->y};
  if (std::max({x[0], x[1], x[2]}) - std::min({x[0], x[1], x[2]}) >= max_lane_extent ||
      std::max({y[0], y[1], y[2]}) - std::min({y[0], y[1], y[2]}) >= max_lane_extent)
    return false;
  const int x0 = std::max(b.px0, r.x0), x1 = std::min(b.px1, r.x0 + r.w - 1);
  const int y0 = std::max(b.py0, r.y0), y1 = std::min(b.py1, r.y0 + r.h - 1);
  if (x0 > x1 || y0 > y1) return true;
  const int64_t cx = int64_t(x0) * subpixel_one + subpixel_one / 2;
  const int64_t cy = int64_t(y0) * subpixel_one + subpixel_one / 2;
  // edge e (opposite corner e): its top-left bias, its value at the first group's lanes, and
  // its steps per group to the right and per row up. The lanes add in unsigned arithmetic (the
  // values never leave the 32-bit range, and unsigned lanes say so to the compiler: with signed
  // ones, GCC 12's -fsanitize=undefined -fno-sanitize-recover build computed wrong coverage);
  // they are read as signed for the tests and the barycentrics
  struct Edge {
    uint32_t bias;
    Unsigned8 row;
    uint32_t step_x, step_y;
  };
  auto edge = [&](int e) {
    const int i = (e + 1) % 3, j = (e + 2) % 3;
    const int64_t dx = int64_t(x[j]) - x[i], dy = int64_t(y[j]) - y[i];
    const int32_t bias = dy < 0 || (dy == 0 && dx < 0) ? 0 : -1;
    const int32_t start = int32_t(dx * (cy - y[i]) - dy * (cx - x[i]) + bias);
    const int32_t step = int32_t(-dy * subpixel_one);
    return Edge{uint32_t(bias), (Unsigned8{} + uint32_t(start)) + (Unsigned8)lane_index * uint32_t(step),
                uint32_t(step) * uint32_t(group), uint32_t(int32_t(dx * subpixel_one))};
  };
  Edge e0 = edge(0), e1 = edge(1), e2 = edge(2);
  const std::size_t base = it.layer * std::size_t(r.w) * std::size_t(r.h);
  const Float8 inv_area = Float8{} + float(1.0 / double(swapped ? -b.area : b.area)), one = Float8{} + 1.0f;
  const Float8 z0 = Float8{} + v[0]->z, z1 = Float8{} + v[1]->z, z2 = Float8{} + v[2]->z;
  const Float8 w0 = Float8{} + v[0]->inv_w, w1 = Float8{} + v[1]->inv_w, w2 = Float8{} + v[2]->inv_w;
  const Int8 tri = Int8{} + int32_t(it.tri);
  const Int8 front = Int8{} + (swapped ? 0 : 1);
  for (int py = y0; py <= y1; ++py) {
    Unsigned8 value0 = e0.row, value1 = e1.row, value2 = e2.row;  // the edges at the group's pixels
    for (int px = x0; px <= x1; px += int(group)) {
      const Int8 inside = ((Int8)(value0 | value1 | value2) >= 0) & (lane_index <= x1 - px);
      const Float8 l0 = to_float((Int8)(value0 - e0.bias)) * inv_area, l1 = to_float((Int8)(value1 - e1.bias)) * inv_area;
      const Float8 l2 = one - l0 - l1;
      const Float8 z = l0 * z0 + l1 * z1 + l2 * z2;
      const std::size_t i = base + std::size_t(py - r.y0) * r.w + std::size_t(px - r.x0);
      const Float8 stored = load8(planes.depth + i);
      const Int8 stored_tri = load8(planes.tri + i);  // (a stale value where the depth is infinite: no tie)
      const Int8 nearer = inside & ((z < stored) | ((z == stored) & ((Unsigned8)tri < (Unsigned8)stored_tri)));
      if (any(nearer)) {  // source_barycentrics of an unclipped triangle
        const Float8 q0 = l0 * w0, q1 = l1 * w1, q2 = l2 * w2;
        const Float8 inv = one / (q0 + q1 + q2);
        const Float8 b1 = (swapped ? q2 : q1) * inv, b2 = (swapped ? q1 : q2) * inv;
        store8(planes.depth + i, nearer ? z : stored);
        store8(planes.tri + i, nearer ? tri : stored_tri);
        store8(planes.b1 + i, nearer ? b1 : load8(planes.b1 + i));
        store8(planes.b2 + i, nearer ? b2 : load8(planes.b2 + i));
        store8(planes.front + i, nearer ? front : load8(planes.front + i));
      }
      value0 += e0.step_x;  // (only triangles wider than a group take this step)
      value1 += e1.step_x;
      value2 += e2.step_x;
    }
    e0.row += e0.step_y;
    e1.row += e1.step_y;
    e2.row += e2.step_y;
  }
  return true;
}

// nearest fragment of every layer at every pixel of the tile (layer-major planes). The order of
// the triangles does not matter (test_fragment's order is total), which allows the front faces
// first and then the back faces, which a closed layer hides behind its front faces: a back face
// whose nearest corner is behind the farthest stored depth of every block it touches can fail
// no test but every one, so it is not rasterized at all.
STRATA_CPU_CLONES __attribute__((flatten)) void nearest_fragments(const Scene& scene, int tile, const TileTarget& r,
                                                                   bool count, TileScratch& scratch) {
  const std::size_t n = std::size_t(r.w) * r.h;
  const std::size_t k = scene.layers.size();
  scratch.depth.assign(k * n + group, std::numeric_limits<float>::infinity());
  size_hit_planes(scratch, k, n);
  if (count) scratch.counts.assign(n, 0);
  const NearestPlanes planes{scratch.depth.data(), scratch.hit_tri.data(), scratch.hit_b1.data(), scratch.hit_b2.data(),
                             scratch.front.data()};
  float* depth = planes.depth;
  uint32_t* counts = scratch.counts.data();
  const int tx1 = r.x0 + r.w - 1, ty1 = r.y0 + r.h - 1;
  if (count) {  // the diagnostics count every fragment: nothing may be skipped
    for_each_in_tile(scene, tile, [&](const Setup& s) {
      const std::size_t base = std::size_t(s.layer) * n;
      rasterize(s, r.x0, r.y0, tx1, ty1, [&](int px, int py, float z, float l0, float l1, float l2) {
        const std::size_t p = std::size_t(py - r.y0) * r.w + (px - r.x0);
        ++counts[p];
        test_fragment(s, planes, base + p, z, l0, l1, l2);
      });
    });
    return;
  }
  auto draw = [&](const Setup& s) {
    const std::size_t base = std::size_t(s.layer) * n;
    rasterize(s, r.x0, r.y0, tx1, ty1, [&](int px, int py, float z, float l0, float l1, float l2) {
      test_fragment(s, planes, base + std::size_t(py - r.y0) * r.w + (px - r.x0), z, l0, l1, l2);
    });
  };
  auto draw_whole = [&](const ItemTriangle& it, const Bounds& b) {
    if (test_triangle_in_lanes(it, b, planes, r)) return;
    Setup s;
    make_item_setup(scene, it, s);
    draw(s);
  };
  auto bounds_of = [&](const ItemTriangle& it) {
    Bounds b{};  // (binned triangles always have bounds)
    triangle_bounds(scene, *it.corner[0], *it.corner[1], *it.corner[2], b);
    return b;
  };
  auto every_chunk = [](const Chunk&) { return true; };
  for_each_item_in_tile_facing(scene, tile, true, every_chunk, draw,
                               [&](const ItemTriangle& it) { draw_whole(it, bounds_of(it)); });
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
  // the farthest of each layer over the whole tile: a chunk whose back faces in the tile are all
  // behind it for each of its layers has none to draw here (the same test as maybe_visible's
  // for every block, made once for all of them)
  std::vector<float>& tile_far = scratch.tile_far;
  tile_far.assign(k, 0.0f);
  for (std::size_t l = 0; l < k; ++l)
    for (int b = 0; b < blocks_per_side * blocks_per_side; ++b)
      tile_far[l] = std::max(tile_far[l], block_far[l * blocks_per_side * blocks_per_side + std::size_t(b)]);
  auto may_show_back_faces = [&](const Chunk& c) {
    const float nearest = c.back_depth[std::size_t(tile)] - depth_rounding;
    for (std::size_t l = c.first_layer; l <= c.last_layer; ++l)
      if (!(nearest > tile_far[l])) return true;
    return false;
  };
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
  for_each_item_in_tile_facing(
      scene, tile, false, may_show_back_faces,
      [&](const Setup& s) {
        if (maybe_visible(s.layer, s.px0, s.py0, s.px1, s.py1, s.z_min)) draw(s);
      },
      [&](const ItemTriangle& it) {
        const Bounds b = bounds_of(it);
        if (maybe_visible(it.layer, b.px0, b.py0, b.px1, b.py1, std::min({it.corner[0]->z, it.corner[1]->z, it.corner[2]->z})))
          draw_whole(it, b);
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
  if (scene.section) {  // (a back face skipped above was behind a stored front face: no cap changes)
    const std::size_t n = std::size_t(r.w) * r.h;
    find_caps(scene, n, scratch, [&](std::size_t l, std::size_t p) {
      return !scratch.front[l * n + p] && scratch.depth[l * n + p] <= 1.0f;
    });
  }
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

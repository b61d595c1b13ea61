// The reference path of the layer view, the paper's literal method: every fragment of every
// layer is stored per pixel (a counting pass sizes the storage exactly, a prefix sum places
// each pixel's list, a second pass fills it), each list is sorted by depth, and the selection
// rule walks it near to far. Storage is per tile, so memory stays bounded by the tile's
// depth complexity; nothing is ever dropped.
#include <algorithm>
#include <limits>

#include "render_internal.hpp"

namespace strata::render_internal {
namespace {

// near to far; equal depths of one layer keep submission order (as the per-layer depth test)
inline bool nearer(const Fragment& a, const Fragment& b) {
  if (a.depth != b.depth) return a.depth < b.depth;
  if (a.layer != b.layer) return a.layer < b.layer;
  return a.tri < b.tri;
}

void sort_fragments(Fragment* begin, Fragment* end) {
  if (end - begin < 2) return;  // also a tile without fragments, where begin is null
  if (end - begin > 24) {
    std::sort(begin, end, nearer);
    return;
  }
  for (Fragment* i = begin + 1; i < end; ++i) {  // lists are short: insertion sort
    const Fragment f = *i;
    Fragment* j = i;
    for (; j > begin && nearer(f, j[-1]); --j) *j = j[-1];
    *j = f;
  }
}

}  // namespace

Status abuffer_tile(const Scene& scene, int tile, TileScratch& scratch, RenderResult& out) {
  const TileTarget r = tile_rect(scene, tile);
  const std::size_t n = std::size_t(r.w) * r.h;
  const int tx1 = r.x0 + r.w - 1, ty1 = r.y0 + r.h - 1;

  // pass 1: count
  scratch.counts.assign(n, 0);
  uint32_t* counts = scratch.counts.data();
  std::size_t total = 0;
  for_each_in_tile(scene, tile, [&](const Setup& s) {
    rasterize(s, r.x0, r.y0, tx1, ty1, [&](int px, int py, float, float, float, float) {
      ++counts[std::size_t(py - r.y0) * r.w + (px - r.x0)];
      ++total;
    });
  });
  // the fragment lists of every thread's tile share the call's memory budget: a scene too deep
  // for this machine is refused with the size it needs, never truncated, never an abort
  if (total > std::numeric_limits<uint32_t>::max())  // the lists' offsets are 32-bit
    return Status::memory("out of memory while rendering the A-buffer: a 64 x 64 tile holds " + std::to_string(total) +
                          " fragments, more than its lists can index; use path='PER_LAYER', which needs no "
                          "fragment lists");
  const std::size_t held = scratch.fragments.capacity();
  if (total > held) {
    if (!scene.fragment_budget->reserve((total - held) * sizeof(Fragment)))
      return Status::memory("out of memory while rendering the A-buffer: a 64 x 64 tile's fragment lists need " +
                            format_bytes(total * sizeof(Fragment)) + " beside what the other threads hold, over the " +
                            format_bytes(scene.fragment_budget->budget()) +
                            " this render may use; use path='PER_LAYER', which needs no fragment lists");
    scratch.fragments = std::vector<Fragment>();  // the old lists are not needed: grow from empty,
    resize_or_throw(scratch.fragments, total);    // so the capacity is exactly what was reserved
  }

  // prefix sum, then pass 2: fill
  scratch.offsets.resize(n + 1);
  scratch.offsets[0] = 0;
  for (std::size_t p = 0; p < n; ++p) scratch.offsets[p + 1] = scratch.offsets[p] + counts[p];
  scratch.fragments.resize(total);  // within the capacity
  std::vector<uint32_t>& cursor = scratch.counts;  // reused as the fill position of each pixel
  std::copy(scratch.offsets.begin(), scratch.offsets.end() - 1, cursor.begin());
  Fragment* fragments = scratch.fragments.data();
  for_each_in_tile(scene, tile, [&](const Setup& s) {
    rasterize(s, r.x0, r.y0, tx1, ty1, [&](int px, int py, float z, float l0, float l1, float l2) {
      Fragment& f = fragments[cursor[std::size_t(py - r.y0) * r.w + (px - r.x0)]++];
      f.depth = z;
      f.tri = s.tri;
      source_barycentrics(s, l0, l1, l2, f.b1, f.b2);
      f.layer = s.layer;
      f.front = s.front;
    });
  });

  // per pixel: sort, then the selection rule near to far
  const bool diagnostics = scene.settings->diagnostics;
  const std::size_t pixels = std::size_t(scene.width) * scene.height;
  const std::size_t k = scene.layers.size();
  size_hit_planes(scratch, k, n);  // read only where present (scratch.front), which writes them
  thread_local std::vector<uint64_t> back_layers;  // with a section: the layers whose nearest fragment faces away
  if (scene.section) back_layers.assign(n, 0);
  for (int y = 0; y < r.h; ++y)
    for (int x = 0; x < r.w; ++x) {
      const std::size_t p = std::size_t(y) * r.w + x;
      Fragment* begin = fragments + scratch.offsets[p];
      Fragment* end = fragments + scratch.offsets[p + 1];
      sort_fragments(begin, end);
      uint64_t seen = 0;
      int32_t front_layer = -1;
      for (Fragment* f = begin; f < end; ++f) {
        const uint64_t bit = uint64_t(1) << f->layer;
        if (seen & bit) continue;  // a later fragment of a decided layer: ignored (folds)
        seen |= bit;
        if (f->front) {  // the layer's nearest fragment faces us: present
          const std::size_t i = std::size_t(f->layer) * n + p;
          scratch.front[i] = 1;
          scratch.hit_tri[i] = f->tri;
          scratch.hit_b1[i] = f->b1;
          scratch.hit_b2[i] = f->b2;
          if (front_layer < 0) front_layer = f->layer;
        } else if (scene.section) {  // we look through a hole at its back face: absent, or the cut
          back_layers[p] |= bit;
        }
        if (seen == (k == 64 ? ~uint64_t(0) : (uint64_t(1) << k) - 1)) break;
      }
      if (diagnostics) {
        const std::size_t o = std::size_t(r.y0 + y) * scene.width + (r.x0 + x);
        out.fragment_count[o] = static_cast<uint32_t>(end - begin);
        out.front_layer[o] = front_layer;
        for (std::size_t l = 0; l < k; ++l) out.layer_depth[l * pixels + o] = 1.0f;
        uint64_t written = 0;
        for (Fragment* f = begin; f < end; ++f) {
          const uint64_t bit = uint64_t(1) << f->layer;
          if (written & bit) continue;
          written |= bit;
          out.layer_depth[std::size_t(f->layer) * pixels + o] = f->depth;
        }
      }
    }
  if (scene.section)
    find_caps(scene, n, scratch, [&](std::size_t l, std::size_t p) { return (back_layers[p] >> l) & 1u; });
  resolve_tile(scene, r, scratch, out);
  return {};
}

}  // namespace strata::render_internal

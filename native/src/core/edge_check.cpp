// Watertightness of an indexed triangle mesh after welding by exact (scaled) position: the
// same check a slicer makes on an STL, where only coordinates connect triangles.
#include <algorithm>
#include <cstring>
#include <vector>

#include "strata/edge_check.hpp"

namespace strata {
namespace {

uint64_t mix(uint64_t h) {
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdull;
  h ^= h >> 33;
  h *= 0xc4ceb9fe1a85ec53ull;
  h ^= h >> 33;
  return h;
}

}  // namespace

std::vector<uint32_t> weld_vertices(const float* positions, std::size_t vertex_count, float scale) {
  std::size_t capacity = 16;
  while (capacity < vertex_count * 2) capacity <<= 1;
  std::vector<uint32_t> table(capacity, UINT32_MAX);  // representative vertex per slot
  std::vector<uint32_t> id(vertex_count);
  std::vector<float> scaled(vertex_count * 3);
  for (std::size_t i = 0; i < vertex_count * 3; ++i) scaled[i] = positions[i] * scale;
  for (std::size_t v = 0; v < vertex_count; ++v) {
    uint32_t bits[3];
    for (int k = 0; k < 3; ++k) {
      float f = scaled[v * 3 + k];
      if (f == 0.0f) f = 0.0f;  // -0 welds with +0
      std::memcpy(&bits[k], &f, 4);
    }
    uint64_t h = mix((uint64_t(bits[0]) << 32 | bits[1]) ^ mix(bits[2]));
    std::size_t slot = h & (capacity - 1);
    for (;;) {
      const uint32_t r = table[slot];
      if (r == UINT32_MAX) {
        table[slot] = static_cast<uint32_t>(v);
        id[v] = static_cast<uint32_t>(v);
        break;
      }
      if (scaled[r * 3] == scaled[v * 3] && scaled[r * 3 + 1] == scaled[v * 3 + 1] &&
          scaled[r * 3 + 2] == scaled[v * 3 + 2]) {
        id[v] = r;
        break;
      }
      slot = (slot + 1) & (capacity - 1);
    }
  }
  return id;
}

EdgeCheck check_edges(const float* positions, std::size_t vertex_count, const int32_t* tri_vertices,
                      std::size_t triangle_count, float scale) {
  EdgeCheck result;
  const std::vector<uint32_t> id = weld_vertices(positions, vertex_count, scale);
  // edges grouped by their lower welded vertex (CSR), each entry: higher vertex * 2 + direction
  std::vector<uint32_t> start(vertex_count + 1, 0);
  auto for_each_edge = [&](auto&& f) {
    for (std::size_t t = 0; t < triangle_count; ++t) {
      const uint32_t a = id[tri_vertices[t * 3]], b = id[tri_vertices[t * 3 + 1]], c = id[tri_vertices[t * 3 + 2]];
      const uint32_t e[3][2] = {{a, b}, {b, c}, {c, a}};
      for (const auto& edge : e) {
        if (edge[0] == edge[1]) continue;  // a corner welded onto its neighbour: no edge
        f(edge[0], edge[1]);
      }
    }
  };
  for_each_edge([&](uint32_t u, uint32_t v) { ++start[std::min(u, v) + 1]; });
  for (std::size_t i = 0; i < vertex_count; ++i) start[i + 1] += start[i];
  std::vector<uint64_t> entries(start[vertex_count]);
  std::vector<uint32_t> fill(start.begin(), start.end() - 1);
  for_each_edge([&](uint32_t u, uint32_t v) {
    const uint32_t lo = std::min(u, v), hi = std::max(u, v);
    entries[fill[lo]++] = uint64_t(hi) << 1 | (u < v ? 0u : 1u);
  });
  for (std::size_t v = 0; v < vertex_count; ++v) {
    uint64_t* first = entries.data() + start[v];
    uint64_t* last = entries.data() + start[v + 1];
    std::sort(first, last);
    for (uint64_t* run = first; run != last;) {
      uint64_t* end = run;
      std::size_t forward = 0, backward = 0;
      while (end != last && (*end >> 1) == (*run >> 1)) {
        (*end & 1 ? backward : forward) += 1;
        ++end;
      }
      const std::size_t uses = forward + backward;
      ++result.edges;
      if (uses == 1) ++result.open_edges;
      else if (uses > 2) ++result.non_manifold_edges;
      else if (forward != 1) ++result.misoriented_edges;
      run = end;
    }
  }
  return result;
}

}  // namespace strata

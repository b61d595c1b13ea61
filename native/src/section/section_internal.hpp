// Internal to native/src/section/: the crossing of an edge with the plane, shared by the loops and
// the sectioned print so that both get the very same points.
#pragma once

#include <algorithm>
#include <cstdint>

namespace strata::section_detail {

inline uint64_t edge_key(uint32_t a, uint32_t b) {
  const uint32_t lo = std::min(a, b), hi = std::max(a, b);
  return uint64_t(lo) << 32 | hi;
}

inline bool lexicographic_less(const float* a, const float* b) {
  for (int i = 0; i < 3; ++i)
    if (a[i] != b[i]) return a[i] < b[i];
  return false;
}

// canonical edge order: the two triangles of an edge (and two layers sharing it) must get
// bit-identical points. dp, dq: the endpoints' signed distances (one >= 0, the other < 0).
inline void crossing(const float* p, const float* q, double dp, double dq, double out[3]) {
  const bool p_low = lexicographic_less(p, q);
  const float* lo = p_low ? p : q;
  const float* hi = p_low ? q : p;
  const double dlo = p_low ? dp : dq, dhi = p_low ? dq : dp;
  const float* exact = dlo == 0.0 ? lo : (dhi == 0.0 ? hi : nullptr);  // a cut through a vertex
  if (exact) {
    for (int i = 0; i < 3; ++i) out[i] = exact[i];
    return;
  }
  const double t = dlo / (dlo - dhi);
  for (int i = 0; i < 3; ++i) out[i] = double(lo[i]) + t * (double(hi[i]) - double(lo[i]));
}

}  // namespace strata::section_detail

// 8 lanes as one value for the renderer's hot loops (GCC / Clang vector extensions: one register
// in the AVX2 and AVX-512 clones, two SSE registers in the baseline one), and the conversions
// between 8 rgba quads (how pixels and texels are stored) and one vector per channel (how the
// loops compute), and the sRGB encode of 8 values. Private to the renderer. (Inline only: the
// build turns off GCC's -Wpsabi notes about passing such vectors by value.)
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace strata::render_internal {

typedef float Float4 __attribute__((vector_size(16)));
typedef float Float8 __attribute__((vector_size(32)));
typedef int32_t Int8 __attribute__((vector_size(32)));
typedef uint32_t Unsigned8 __attribute__((vector_size(32)));  // (for unsigned comparisons)
constexpr std::size_t group = 8;  // lanes of a Float8

inline Float8 load8(const float* p) {
  Float8 x;
  std::memcpy(&x, p, sizeof x);
  return x;
}
inline Int8 load8(const int32_t* p) {
  Int8 x;
  std::memcpy(&x, p, sizeof x);
  return x;
}
inline Int8 load8(const uint32_t* p) {
  Int8 x;
  std::memcpy(&x, p, sizeof x);
  return x;
}
inline void store8(float* p, Float8 x) { std::memcpy(p, &x, sizeof x); }
inline void store8(int32_t* p, Int8 x) { std::memcpy(p, &x, sizeof x); }
inline void store8(uint32_t* p, Int8 x) { std::memcpy(p, &x, sizeof x); }
inline Float8 to_float(Int8 i) { return __builtin_convertvector(i, Float8); }
// true when some lane of a comparison's result (-1 where true) is set
inline bool any(Int8 mask) {
  uint64_t w[4];
  std::memcpy(w, &mask, sizeof w);
  return (w[0] | w[1] | w[2] | w[3]) != 0;
}
// floor per lane, |f| < 2^31 (a comparison is -1 where true)
inline Int8 floor8(Float8 f) {
  const Int8 i = __builtin_convertvector(f, Int8);  // towards zero
  return i + (f < to_float(i));
}

// quads q[0..7] -> channel[c] = (q[0][c], ..., q[7][c]): two quads per register, then a 4 x 4
// transpose in each half (in-lane shuffles, no gathers, which are slow on many processors)
inline void quads_to_channels(const Float4 (&q)[8], Float8 (&channel)[4]) {
  auto pair = [&](int i, int j) { return __builtin_shufflevector(q[i], q[j], 0, 1, 2, 3, 4, 5, 6, 7); };
  const Float8 a = pair(0, 4), b = pair(1, 5), c = pair(2, 6), d = pair(3, 7);
  const Float8 ab_low = __builtin_shufflevector(a, b, 0, 8, 1, 9, 4, 12, 5, 13);    // x0 x1 y0 y1 | x4 x5 y4 y5
  const Float8 ab_high = __builtin_shufflevector(a, b, 2, 10, 3, 11, 6, 14, 7, 15);  // z0 z1 w0 w1 | z4 z5 w4 w5
  const Float8 cd_low = __builtin_shufflevector(c, d, 0, 8, 1, 9, 4, 12, 5, 13);
  const Float8 cd_high = __builtin_shufflevector(c, d, 2, 10, 3, 11, 6, 14, 7, 15);
  channel[0] = __builtin_shufflevector(ab_low, cd_low, 0, 1, 8, 9, 4, 5, 12, 13);
  channel[1] = __builtin_shufflevector(ab_low, cd_low, 2, 3, 10, 11, 6, 7, 14, 15);
  channel[2] = __builtin_shufflevector(ab_high, cd_high, 0, 1, 8, 9, 4, 5, 12, 13);
  channel[3] = __builtin_shufflevector(ab_high, cd_high, 2, 3, 10, 11, 6, 7, 14, 15);
}

// the inverse: channel vectors -> 8 quads
inline void channels_to_quads(const Float8 (&channel)[4], Float4 (&q)[8]) {
  // the same shuffles undo themselves: a 4 x 4 transpose in each half, then the halves apart
  const Float8 xy_low = __builtin_shufflevector(channel[0], channel[1], 0, 8, 1, 9, 4, 12, 5, 13);
  const Float8 xy_high = __builtin_shufflevector(channel[0], channel[1], 2, 10, 3, 11, 6, 14, 7, 15);
  const Float8 zw_low = __builtin_shufflevector(channel[2], channel[3], 0, 8, 1, 9, 4, 12, 5, 13);
  const Float8 zw_high = __builtin_shufflevector(channel[2], channel[3], 2, 10, 3, 11, 6, 14, 7, 15);
  const Float8 a = __builtin_shufflevector(xy_low, zw_low, 0, 1, 8, 9, 4, 5, 12, 13);     // q0 | q4
  const Float8 b = __builtin_shufflevector(xy_low, zw_low, 2, 3, 10, 11, 6, 7, 14, 15);   // q1 | q5
  const Float8 c = __builtin_shufflevector(xy_high, zw_high, 0, 1, 8, 9, 4, 5, 12, 13);   // q2 | q6
  const Float8 d = __builtin_shufflevector(xy_high, zw_high, 2, 3, 10, 11, 6, 7, 14, 15); // q3 | q7
  q[0] = __builtin_shufflevector(a, a, 0, 1, 2, 3);
  q[4] = __builtin_shufflevector(a, a, 4, 5, 6, 7);
  q[1] = __builtin_shufflevector(b, b, 0, 1, 2, 3);
  q[5] = __builtin_shufflevector(b, b, 4, 5, 6, 7);
  q[2] = __builtin_shufflevector(c, c, 0, 1, 2, 3);
  q[6] = __builtin_shufflevector(c, c, 4, 5, 6, 7);
  q[3] = __builtin_shufflevector(d, d, 0, 1, 2, 3);
  q[7] = __builtin_shufflevector(d, d, 4, 5, 6, 7);
}

// log2 per lane of positive normal floats: x = m 2^e with m in [sqrt(1/2), sqrt(2)), then
// log2(m) = 2 atanh(z) / ln 2 with z = (m - 1) / (m + 1), |z| < 0.172, by its series to z^9
// (truncation below 1e-9)
inline Float8 log2_lanes(Float8 x) {
  Int8 bits;
  std::memcpy(&bits, &x, sizeof bits);
  Int8 e = ((bits >> 23) & 0xff) - 127;
  const Int8 mantissa_bits = (bits & 0x7fffff) | 0x3f800000;
  Float8 m;
  std::memcpy(&m, &mantissa_bits, sizeof m);
  const Int8 halve = m > 1.41421356f;  // -1 where true
  m = halve ? m * 0.5f : m;
  e -= halve;
  const Float8 z = (m - 1.0f) / (m + 1.0f), z2 = z * z;
  return to_float(e) + z * 2.88539008f * (1.0f + z2 * (1.0f / 3 + z2 * (1.0f / 5 + z2 * (1.0f / 7 + z2 * (1.0f / 9)))));
}

// 2^t per lane for t in [-126, 127]: 2^i 2^f with i = round(t), f in [-1/2, 1/2], exp(f ln 2)
// by its series to the 7th power (truncation about 1e-9)
inline Float8 exp2_lanes(Float8 t) {
  const Int8 i = floor8(t + 0.5f);
  const Float8 x = (t - to_float(i)) * 0.693147181f;
  const Float8 exp_x =
      1.0f + x * (1.0f + x * (0.5f + x * (1.0f / 6 + x * (1.0f / 24 + x * (1.0f / 120 + x * (1.0f / 720 + x * (1.0f / 5040)))))));
  const Int8 scale_bits = (i + 127) << 23;
  Float8 scale;
  std::memcpy(&scale, &scale_bits, sizeof scale);
  return exp_x * scale;
}

// linear -> sRGB per lane (IEC 61966-2-1) without a table, exact to about 1e-7 (far below the
// 1/255 of an 8-bit output): 0 for c <= 0 and for NaN (a bad texel must not become a NaN
// pixel), 1 from 1 up
inline Float8 encode_srgb(Float8 c) {
  const Float8 zero{};
  const Float8 curve = 1.055f * exp2_lanes(log2_lanes(c) * (1.0f / 2.4f)) - 0.055f;  // (garbage where unused)
  Float8 out = c <= 0.0031308f ? c * 12.92f : curve;
  out = c > 0.0f ? out : zero;  // also NaN
  return c >= 1.0f ? zero + 1.0f : out;
}

// sRGB -> linear per lane, exact to about 1e-7 relative: 0 for c <= 0 and for NaN, the curve
// continued above 1 (to infinity where the float range ends)
inline Float8 decode_srgb(Float8 c) {
  const Float8 zero{};
  const Float8 t = log2_lanes((c + 0.055f) * (1.0f / 1.055f)) * 2.4f;
  const Float8 curve = t < 127.0f ? exp2_lanes(t) : zero + __builtin_inff();
  Float8 out = c <= 0.04045f ? c * (1.0f / 12.92f) : curve;
  return c > 0.0f ? out : zero;  // also NaN
}

}  // namespace strata::render_internal

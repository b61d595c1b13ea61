// The base-colour texture of a print: texels under the window become (255,255,255,0).
#include "strata/texture_rewrite.hpp"

#include <algorithm>
#include <cmath>

namespace strata {
namespace {

constexpr uint8_t overlap_bit = 1;  // the closed texel square touches an inside triangle
constexpr uint8_t centre_bit = 2;   // the texel centre is covered by an inside triangle
constexpr uint8_t conflict_bit = 4;
constexpr int tile_shift = 5;       // 32 x 32 texel tiles flag where inside centres are

// at most this many repeats of the texture are scanned for one triangle (pathological UVs)
constexpr long max_repeats = 4;

inline int wrap(long i, int n) {
  long m = i % n;
  return int(m < 0 ? m + n : m);
}

inline double cross(double ax, double ay, double bx, double by) { return ax * by - ay * bx; }

inline bool point_less(const double* a, const double* b) { return a[0] < b[0] || (a[0] == b[0] && a[1] < b[1]); }

void clamp_range(long& lo, long& hi, int n) {
  if (hi - lo + 1 > max_repeats * n) hi = lo + max_repeats * n - 1;
}

template <class F>
void overlapped(const double p_in[3][2], int w, int h, F&& f) {
  double p[3][2] = {{p_in[0][0], p_in[0][1]}, {p_in[1][0], p_in[1][1]}, {p_in[2][0], p_in[2][1]}};
  const double minx = std::min({p[0][0], p[1][0], p[2][0]}), maxx = std::max({p[0][0], p[1][0], p[2][0]});
  const double miny = std::min({p[0][1], p[1][1], p[2][1]}), maxy = std::max({p[0][1], p[1][1], p[2][1]});
  // texel x is the closed square [x, x+1]: it touches [minx, maxx] when x+1 >= minx and x <= maxx
  long x0 = long(std::ceil(minx)) - 1, x1 = long(std::floor(maxx));
  long y0 = long(std::ceil(miny)) - 1, y1 = long(std::floor(maxy));
  clamp_range(x0, x1, w);
  clamp_range(y0, y1, h);
  const double area2 = cross(p[1][0] - p[0][0], p[1][1] - p[0][1], p[2][0] - p[0][0], p[2][1] - p[0][1]);
  if (area2 < 0) {
    std::swap(p[1][0], p[2][0]);
    std::swap(p[1][1], p[2][1]);
  }
  if (area2 != 0.0) {
    double ex[3], ey[3], ax[3], ay[3];
    int cx[3], cy[3];  // which corner of a texel square maximises each edge function
    for (int k = 0; k < 3; ++k) {
      const double* a = p[k];
      const double* b = p[(k + 1) % 3];
      ex[k] = b[0] - a[0];
      ey[k] = b[1] - a[1];
      ax[k] = a[0];
      ay[k] = a[1];
      cx[k] = ey[k] < 0 ? 1 : 0;
      cy[k] = ex[k] > 0 ? 1 : 0;
    }
    for (long y = y0; y <= y1; ++y)
      for (long x = x0; x <= x1; ++x) {
        bool touches = true;
        for (int k = 0; k < 3 && touches; ++k)
          touches = ex[k] * (double(y + cy[k]) - ay[k]) - ey[k] * (double(x + cx[k]) - ax[k]) >= 0.0;
        if (touches) f(wrap(x, w), wrap(y, h));
      }
    return;
  }
  // zero area: a segment (or a point), touched where the line passes between the corners
  int a = 0, b = 1;
  double best = -1;
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j) {
      const double d = std::hypot(p[j][0] - p[i][0], p[j][1] - p[i][1]);
      if (d > best) { best = d; a = i; b = j; }
    }
  const double ex = p[b][0] - p[a][0], ey = p[b][1] - p[a][1];
  for (long y = y0; y <= y1; ++y)
    for (long x = x0; x <= x1; ++x) {
      if (best > 0) {
        double lo = 0, hi = 0;
        for (int c = 0; c < 4; ++c) {
          const double v = ex * (double(y + (c >> 1)) - p[a][1]) - ey * (double(x + (c & 1)) - p[a][0]);
          if (c == 0 || v < lo) lo = v;
          if (c == 0 || v > hi) hi = v;
        }
        if (lo > 0 || hi < 0) continue;
      }
      f(wrap(x, w), wrap(y, h));
    }
}

// centre coverage with a tie rule on canonically ordered edges: a centre on an edge shared by
// two triangles (traversed in opposite directions) belongs to exactly one of them
template <class F>
void covered_centres(const double p_in[3][2], int w, int h, F&& f) {
  double p[3][2] = {{p_in[0][0], p_in[0][1]}, {p_in[1][0], p_in[1][1]}, {p_in[2][0], p_in[2][1]}};
  const double area2 = cross(p[1][0] - p[0][0], p[1][1] - p[0][1], p[2][0] - p[0][0], p[2][1] - p[0][1]);
  if (area2 == 0.0) return;
  if (area2 < 0) {
    std::swap(p[1][0], p[2][0]);
    std::swap(p[1][1], p[2][1]);
  }
  const double minx = std::min({p[0][0], p[1][0], p[2][0]}), maxx = std::max({p[0][0], p[1][0], p[2][0]});
  const double miny = std::min({p[0][1], p[1][1], p[2][1]}), maxy = std::max({p[0][1], p[1][1], p[2][1]});
  long x0 = long(std::ceil(minx - 0.5)), x1 = long(std::floor(maxx - 0.5));
  long y0 = long(std::ceil(miny - 0.5)), y1 = long(std::floor(maxy - 0.5));
  if (x1 < x0 || y1 < y0) return;
  clamp_range(x0, x1, w);
  clamp_range(y0, y1, h);
  struct Edge {
    const double* from;  // canonical (lexicographically smaller) endpoint
    double dx, dy;       // canonical direction
    double sign;         // +1 when the triangle runs along the canonical direction
    bool tie_inside;
  } e[3];
  for (int k = 0; k < 3; ++k) {
    const double* a = p[k];
    const double* b = p[(k + 1) % 3];
    const bool forward = point_less(a, b);
    const double* lo = forward ? a : b;
    const double* hi = forward ? b : a;
    e[k].from = lo;
    e[k].dx = hi[0] - lo[0];
    e[k].dy = hi[1] - lo[1];
    e[k].sign = forward ? 1.0 : -1.0;
    const double tx = b[0] - a[0], ty = b[1] - a[1];  // the triangle's own direction
    e[k].tie_inside = ty > 0 || (ty == 0 && tx < 0);
  }
  for (long y = y0; y <= y1; ++y) {
    const double qy = double(y) + 0.5;
    for (long x = x0; x <= x1; ++x) {
      const double qx = double(x) + 0.5;
      bool in = true;
      for (int k = 0; k < 3 && in; ++k) {
        const double v = e[k].sign * (e[k].dx * (qy - e[k].from[1]) - e[k].dy * (qx - e[k].from[0]));
        in = v > 0 || (v == 0 && e[k].tie_inside);
      }
      if (in) f(wrap(x, w), wrap(y, h));
    }
  }
}

void texel_triangle(const float* uv, int w, int h, double p[3][2]) {
  for (int k = 0; k < 3; ++k) {
    p[k][0] = double(uv[k * 2]) * w;
    p[k][1] = double(uv[k * 2 + 1]) * h;
  }
}

uint8_t encode_srgb(float linear) {
  if (!std::isfinite(linear) || linear <= 0.0f) return 0;
  if (linear >= 1.0f) return 255;
  const float s = linear <= 0.0031308f ? linear * 12.92f : 1.055f * std::pow(linear, 1.0f / 2.4f) - 0.055f;
  return uint8_t(std::lround(s * 255.0f));
}

// round(v * 255) for v in [0, 1]; NaN and negatives give 0 (the comparison is false for NaN)
inline uint8_t quantise(float v) {
  const float c = v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f;
  return uint8_t(int(c * 255.0f + 0.5f));
}

}  // namespace

void for_each_overlapped_texel(const double p[3][2], int width, int height, const std::function<void(int, int)>& f) {
  overlapped(p, width, height, f);
}

std::array<uint8_t, 4> linear_to_srgb8(const float rgba[4]) {
  return {encode_srgb(rgba[0]), encode_srgb(rgba[1]), encode_srgb(rgba[2]), quantise(rgba[3])};
}

Status convert_to_rgba8(const ImageView& source, SourceEncoding encoding, bool force_opaque, ImageRGBA8& out,
                        std::size_t* non_opaque) {
  if (source.empty()) return Status::invalid("base-colour image has no pixels");
  STRATA_TRY(check_image_size(source.width, source.height, "base-colour image"));
  out.width = source.width;
  out.height = source.height;
  out.pixels.resize(out.pixel_count_bytes());
  const std::size_t n = source.pixel_count();
  std::size_t translucent = 0;
  uint8_t table[4096];  // sRGB encoding of linear values in 1/4095 steps
  if (encoding == SourceEncoding::linear)
    for (int i = 0; i < 4096; ++i) table[i] = encode_srgb(float(i) / 4095.0f);
  const float* src = source.rgba;
  uint8_t* dst = out.pixels.data();
  if (source.bytes) {
    // an 8-bit source: each byte through the same formulas as its float b / 255 below, once per
    // value (for sRGB that is the byte itself)
    uint8_t color[256], alpha[256];
    for (int b = 0; b < 256; ++b) {
      const float v = byte_to_float(uint8_t(b));
      alpha[b] = quantise(v);
      color[b] = encoding == SourceEncoding::srgb ? quantise(v) : (!(v > 0.0f) ? 0 : (v >= 1.0f ? 255 : table[int(v * 4095.0f + 0.5f)]));
    }
    for (std::size_t i = 0; i < n * 4; ++i) dst[i] = (i & 3) == 3 ? alpha[source.bytes[i]] : color[source.bytes[i]];
  } else if (encoding == SourceEncoding::srgb) {
    // fixed-size chunks so that -O2 vectorises; max(0, NaN) is 0, so NaN becomes 0
    std::size_t i = 0;
    for (; i + 16 <= n * 4; i += 16)
      for (int k = 0; k < 16; ++k) {
        const float c = std::min(255.0f, std::max(0.0f, src[i + std::size_t(k)] * 255.0f + 0.5f));
        dst[i + std::size_t(k)] = uint8_t(int32_t(c));
      }
    for (; i < n * 4; ++i) dst[i] = quantise(src[i]);
  } else {
    for (std::size_t i = 0; i < n * 4; ++i) {
      const float v = src[i];
      dst[i] = (i & 3) == 3 ? quantise(v) : (!(v > 0.0f) ? 0 : (v >= 1.0f ? 255 : table[int(v * 4095.0f + 0.5f)]));
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    translucent += dst[i * 4 + 3] < 255;
    if (force_opaque) dst[i * 4 + 3] = 255;
  }
  if (non_opaque) *non_opaque = translucent;
  return {};
}

Status rewrite_texture(ImageRGBA8& image, const float* corner_uvs, const uint64_t* inside, std::size_t triangle_count,
                       std::vector<float>& out_uvs, TextureRewriteStats& stats, Progress* progress) {
  stats = TextureRewriteStats{};
  const int w = image.width, h = image.height;
  STRATA_TRY(check_image_size(w, h, "base-colour image"));
  if (image.pixels.size() != image.pixel_count_bytes())
    return Status::invalid("base-colour image: pixel buffer does not match its size");
  for (std::size_t i = 0; i < triangle_count * 6; ++i) {
    const float v = corner_uvs[i];
    if (!std::isfinite(v) || std::fabs(v) > 1e6f)
      return Status::invalid("UV of triangle " + std::to_string(i / 6) + " is not a finite value in [-1e6, 1e6]");
    if (v < 0.0f || v > 1.0f) stats.uvs_outside_unit_square = true;
  }

  std::vector<uint8_t> mask(std::size_t(w) * h, 0);
  const int tiles_x = ((w - 1) >> tile_shift) + 1, tiles_y = ((h - 1) >> tile_shift) + 1;
  std::vector<uint8_t> tile_has_centre(std::size_t(tiles_x) * tiles_y, 0);
  double p[3][2];
  for (std::size_t t = 0; t < triangle_count; ++t) {
    if (!inside[t]) continue;
    ++stats.inside_triangles;
    texel_triangle(corner_uvs + t * 6, w, h, p);
    overlapped(p, w, h, [&](int x, int y) { mask[std::size_t(y) * w + x] |= overlap_bit; });
    covered_centres(p, w, h, [&](int x, int y) {
      mask[std::size_t(y) * w + x] |= centre_bit;
      tile_has_centre[std::size_t(y >> tile_shift) * tiles_x + (x >> tile_shift)] = 1;
    });
  }
  if (!Progress::step(progress, 0.0)) return Status::cancelled();
  if (stats.inside_triangles > 0) {
    for (std::size_t t = 0; t < triangle_count; ++t) {
      if (inside[t]) continue;
      if ((t & 0x3FFF) == 0 && Progress::cancelled(progress)) return Status::cancelled();
      texel_triangle(corner_uvs + t * 6, w, h, p);
      // skip triangles whose centres cannot meet an inside centre (most of them)
      const double minx = std::min({p[0][0], p[1][0], p[2][0]}), maxx = std::max({p[0][0], p[1][0], p[2][0]});
      const double miny = std::min({p[0][1], p[1][1], p[2][1]}), maxy = std::max({p[0][1], p[1][1], p[2][1]});
      long x0 = long(std::floor(minx)) >> tile_shift, x1 = long(std::floor(maxx)) >> tile_shift;
      long y0 = long(std::floor(miny)) >> tile_shift, y1 = long(std::floor(maxy)) >> tile_shift;
      x1 = std::min(x1, x0 + long(tiles_x) - 1);
      y1 = std::min(y1, y0 + long(tiles_y) - 1);
      bool near = false;
      for (long ty = y0; ty <= y1 && !near; ++ty)
        for (long tx = x0; tx <= x1 && !near; ++tx)
          near = tile_has_centre[std::size_t(wrap(ty, tiles_y)) * tiles_x + wrap(tx, tiles_x)] != 0;
      if (!near) continue;
      covered_centres(p, w, h, [&](int x, int y) {
        uint8_t& m = mask[std::size_t(y) * w + x];
        if ((m & centre_bit) && !(m & conflict_bit)) {
          m |= conflict_bit;
          ++stats.conflict_texels;
        }
      });
    }
  }

  if (stats.conflict_texels == 0) {
    out_uvs.assign(corner_uvs, corner_uvs + triangle_count * 6);
    for (std::size_t i = 0; i < mask.size(); ++i) {
      if (!(mask[i] & overlap_bit)) continue;
      uint8_t* d = image.pixels.data() + i * 4;
      d[0] = d[1] = d[2] = 255;
      d[3] = 0;
      ++stats.texels_rewritten;
    }
    return {};
  }

  // fallback: the texture stays as it is, a transparent strip is added on top
  stats.tile_fallback = true;
  const int extra = fallback_strip_rows;
  if (h > max_image_side - extra) return Status::memory("base-colour image is too tall for the transparent tile");
  const int h2 = h + extra;
  STRATA_TRY(check_image_size(w, h2, "base-colour image with transparent tile"));
  const std::size_t row = std::size_t(w) * 4;
  image.pixels.resize(row * h2);
  image.height = h2;
  for (int g = 0; g < fallback_gutter_rows; ++g)
    std::copy_n(image.pixels.data() + row * (h - 1), row, image.pixels.data() + row * (h + g));
  for (int g = 0; g < fallback_gutter_rows; ++g)
    std::copy_n(image.pixels.data(), row, image.pixels.data() + row * (h2 - 1 - g));
  for (int y = h + fallback_gutter_rows; y < h + fallback_gutter_rows + fallback_transparent_rows; ++y)
    for (int x = 0; x < w; ++x) {
      uint8_t* d = image.pixels.data() + row * y + std::size_t(x) * 4;
      d[0] = d[1] = d[2] = 255;
      d[3] = 0;
    }
  const float v_scale = float(double(h) / double(h2));
  const float tile_v = float((double(h) + fallback_gutter_rows + fallback_transparent_rows / 2.0) / double(h2));
  out_uvs.resize(triangle_count * 6);
  for (std::size_t t = 0; t < triangle_count; ++t)
    for (int k = 0; k < 3; ++k) {
      float* d = &out_uvs[t * 6 + k * 2];
      if (inside[t]) {
        d[0] = 0.5f;
        d[1] = tile_v;
      } else {
        d[0] = corner_uvs[t * 6 + k * 2];
        d[1] = corner_uvs[t * 6 + k * 2 + 1] * v_scale;
      }
    }
  return {};
}

Status generate_texture(const std::vector<std::array<uint8_t, 4>>& colours, const int32_t* tri_materials,
                        const uint64_t* inside, std::size_t triangle_count, ImageRGBA8& image,
                        std::vector<float>& out_uvs, TextureRewriteStats& stats) {
  stats = TextureRewriteStats{};
  stats.generated = true;
  if (colours.empty()) return Status::invalid("generated texture needs at least one colour");
  if (colours.size() > 4096) return Status::invalid("generated texture: too many materials");
  constexpr int tile = 4;
  const int tiles = int(colours.size()) + 1;
  image.width = tile * tiles;
  image.height = tile;
  image.pixels.assign(image.pixel_count_bytes(), 0);
  for (int y = 0; y < tile; ++y)
    for (int x = 0; x < image.width; ++x) {
      const int m = x / tile;
      uint8_t* d = image.texel(x, y);
      if (m < int(colours.size())) {
        std::copy(colours[std::size_t(m)].begin(), colours[std::size_t(m)].end(), d);
        d[3] = 255;
      } else {
        d[0] = d[1] = d[2] = 255;
        d[3] = 0;
      }
    }
  out_uvs.resize(triangle_count * 6);
  for (std::size_t t = 0; t < triangle_count; ++t) {
    int m = inside[t] ? tiles - 1 : (tri_materials ? tri_materials[t] : 0);
    if (m < 0 || m >= tiles - 1) m = inside[t] ? tiles - 1 : 0;
    if (inside[t]) ++stats.inside_triangles;
    const float u = float((m * tile + tile / 2.0) / image.width);
    for (int k = 0; k < 3; ++k) {
      out_uvs[t * 6 + k * 2] = u;
      out_uvs[t * 6 + k * 2 + 1] = 0.5f;
    }
  }
  return {};
}

}  // namespace strata

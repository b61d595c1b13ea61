// The generated sample artifacts: a painted three-layer vessel and the paper's three plates.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "strata/height_to_normal.hpp"
#include "strata/image.hpp"
#include "strata/sample.hpp"

namespace strata {
namespace {

constexpr double pi = 3.14159265358979323846;

struct ProfilePoint {
  double r, z;
};

// a closed solid of sphere topology: `rings` intervals from the bottom pole (ring 0) to the top
// pole (ring `rings`), `segments` around. point(i, j) gives ring i's vertex j (poles: j ignored).
// Faces CCW seen from outside: quads (i,j) (i,j+1) (i+1,j+1) (i+1,j), triangle fans at the poles.
template <class PointFn>
void grid_solid(int rings, int segments, PointFn point, const std::vector<double>& ring_v, PolyMesh& out) {
  out = PolyMesh{};
  const int ring_vertices = (rings - 1) * segments;
  out.positions.reserve(static_cast<std::size_t>(ring_vertices + 2) * 3);
  auto push = [&](const std::array<double, 3>& p) {
    for (double c : p) out.positions.push_back(static_cast<float>(c));
  };
  push(point(0, 0));
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < segments; ++j) push(point(i, j));
  push(point(rings, 0));
  const int top = ring_vertices + 1;
  auto vid = [&](int i, int j) { return i == 0 ? 0 : (i == rings ? top : 1 + (i - 1) * segments + j % segments); };
  auto corner = [&](int i, int j, double u_pole) {
    out.loop_vertices.push_back(vid(i, j));
    const bool pole = i == 0 || i == rings;
    out.loop_uvs.push_back(static_cast<float>(pole ? u_pole : double(j) / segments));  // j == segments: seam u = 1
    out.loop_uvs.push_back(static_cast<float>(ring_v[i]));
  };
  for (int i = 0; i < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      const double u_mid = (j + 0.5) / segments;
      if (i == 0) {
        corner(0, j, u_mid), corner(1, j + 1, u_mid), corner(1, j, u_mid);
        out.face_sizes.push_back(3);
      } else if (i == rings - 1) {
        corner(i, j, u_mid), corner(i, j + 1, u_mid), corner(rings, j, u_mid);
        out.face_sizes.push_back(3);
      } else {
        corner(i, j, u_mid), corner(i, j + 1, u_mid), corner(i + 1, j + 1, u_mid), corner(i + 1, j, u_mid);
        out.face_sizes.push_back(4);
      }
    }
  }
}

// the vessel's outer profile (radius, height) from the bottom pole to the top pole, in metres
const ProfilePoint vessel_profile[] = {
    {0.000, 0.000}, {0.120, 0.000}, {0.135, 0.012}, {0.125, 0.040}, {0.150, 0.090}, {0.205, 0.180},
    {0.235, 0.270}, {0.230, 0.360}, {0.195, 0.440}, {0.140, 0.500}, {0.085, 0.545}, {0.070, 0.590},
    {0.075, 0.630}, {0.100, 0.655}, {0.095, 0.672}, {0.000, 0.672},
};

ProfilePoint catmull_rom(const ProfilePoint& p0, const ProfilePoint& p1, const ProfilePoint& p2,
                         const ProfilePoint& p3, double t) {
  auto f = [t](double a, double b, double c, double d) {
    return 0.5 * (2 * b + (-a + c) * t + (2 * a - 5 * b + 4 * c - d) * t * t + (-a + 3 * b - 3 * c + d) * t * t * t);
  };
  return {f(p0.r, p1.r, p2.r, p3.r), f(p0.z, p1.z, p2.z, p3.z)};
}

// the smooth outer profile resampled at `rings + 1` points equally spaced in arc length,
// then offset inward by `depth` along its normal (inner layers)
std::vector<ProfilePoint> vessel_rings(int rings, double depth, std::vector<double>& arc_v) {
  const int control = static_cast<int>(sizeof vessel_profile / sizeof vessel_profile[0]);
  std::vector<ProfilePoint> dense;
  const int per_span = 64;
  for (int k = 0; k + 1 < control; ++k) {
    const ProfilePoint& p0 = vessel_profile[std::max(k - 1, 0)];
    const ProfilePoint& p3 = vessel_profile[std::min(k + 2, control - 1)];
    for (int s = 0; s < per_span; ++s)
      dense.push_back(catmull_rom(p0, vessel_profile[k], vessel_profile[k + 1], p3, double(s) / per_span));
  }
  dense.push_back(vessel_profile[control - 1]);
  std::vector<double> length(dense.size(), 0.0);
  for (std::size_t k = 1; k < dense.size(); ++k)
    length[k] = length[k - 1] + std::hypot(dense[k].r - dense[k - 1].r, dense[k].z - dense[k - 1].z);
  std::vector<ProfilePoint> ring(rings + 1);
  arc_v.assign(rings + 1, 0.0);
  std::size_t k = 0;
  for (int i = 0; i <= rings; ++i) {
    const double target = length.back() * i / rings;
    while (k + 2 < dense.size() && length[k + 1] < target) ++k;
    const double span = length[k + 1] - length[k];
    const double t = span > 0 ? std::clamp((target - length[k]) / span, 0.0, 1.0) : 0.0;
    ring[i] = {dense[k].r + t * (dense[k + 1].r - dense[k].r), dense[k].z + t * (dense[k + 1].z - dense[k].z)};
    arc_v[i] = double(i) / rings;
  }
  ring.front().r = ring.back().r = 0.0;
  if (depth <= 0) return ring;
  std::vector<ProfilePoint> inner(rings + 1);
  for (int i = 0; i <= rings; ++i) {
    const ProfilePoint& a = ring[std::max(i - 1, 0)];
    const ProfilePoint& b = ring[std::min(i + 1, rings)];
    double dr = b.r - a.r, dz = b.z - a.z;
    const double len = std::hypot(dr, dz);
    dr /= len, dz /= len;
    // walking from the bottom pole to the top, the inside lies to the left: (-dz, dr)
    inner[i] = {std::max(ring[i].r - depth * dz, 0.0), ring[i].z + depth * dr};
  }
  inner.front().r = inner.back().r = 0.0;
  return inner;
}

// --- procedural texture helpers

double hash2(int x, int y, int seed) {
  uint32_t h = static_cast<uint32_t>(x) * 374761393u + static_cast<uint32_t>(y) * 668265263u +
               static_cast<uint32_t>(seed) * 2246822519u;
  h = (h ^ (h >> 13)) * 1274126177u;
  return double(h ^ (h >> 16)) / 4294967295.0;
}

// smooth value noise, periodic in x with `period_x` cells (the vessel's seam must not show)
double value_noise(double x, double y, int period_x, int seed) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const double fx = x - x0, fy = y - y0;
  const double sx = fx * fx * (3 - 2 * fx), sy = fy * fy * (3 - 2 * fy);
  auto h = [&](int xi, int yi) { return hash2(((xi % period_x) + period_x) % period_x, yi, seed); };
  const double a = h(x0, y0), b = h(x0 + 1, y0), c = h(x0, y0 + 1), d = h(x0 + 1, y0 + 1);
  return (a + (b - a) * sx) * (1 - sy) + (c + (d - c) * sx) * sy;
}

double fbm(double u, double v, int base_cells, int seed) {
  double sum = 0, amp = 0.5;
  int cells = base_cells;
  for (int o = 0; o < 4; ++o, cells *= 2, amp *= 0.5) sum += amp * value_noise(u * cells, v * cells * 0.5, cells, seed + o);
  return sum;
}

double band(double v, double lo, double hi) { return v >= lo && v < hi ? 1.0 : 0.0; }

// Greek key (meander) in a band: 1 where glaze, 0 where clay; `cells` repeats around
double meander(double u, double v, double lo, double hi, int cells) {
  if (v < lo || v >= hi) return 0.0;
  const double cu = u * cells - std::floor(u * cells), cv = (v - lo) / (hi - lo);
  const int gx = std::min(static_cast<int>(cu * 5), 4), gy = std::min(static_cast<int>(cv * 5), 4);
  static const char key[5][6] = {"#####", "#...#", "#.#.#", "#.#..", "#.###"};
  return key[4 - gy][gx] == '#' ? 1.0 : 0.0;
}

// silhouettes of striding figures in the frieze: unions of ellipses
double figures(double u, double v, double lo, double hi, int count) {
  if (v < lo || v >= hi) return 0.0;
  const double cu = u * count - std::floor(u * count) - 0.5, cv = (v - lo) / (hi - lo);
  auto ellipse = [&](double x, double y, double rx, double ry) {
    const double dx = (cu - x) / rx, dy = (cv - y) / ry;
    return dx * dx + dy * dy <= 1.0;
  };
  const bool body = ellipse(0.0, 0.55, 0.07, 0.2) || ellipse(0.0, 0.85, 0.045, 0.07) ||
                    ellipse(-0.06, 0.22, 0.025, 0.2) || ellipse(0.07, 0.22, 0.025, 0.2) ||
                    ellipse(0.1, 0.6, 0.12, 0.025) || ellipse(0.24, 0.5, 0.05, 0.22);  // arm and shield
  return body ? 1.0 : 0.0;
}

struct VesselSurface {
  double glaze;  // 1 black glaze, 0 bare clay
  double relief;  // height in mm
};

VesselSurface vessel_surface(double u, double v) {
  double glaze = std::max({band(v, 0.0, 0.09), band(v, 0.20, 0.225), band(v, 0.255, 0.28),
                           meander(u, v, 0.30, 0.36, 24), figures(u, v, 0.40, 0.62, 6), band(v, 0.66, 0.68),
                           band(v, 0.74, 1.0)});
  // wear: the glaze flakes off in patches, more near the belly that was handled
  const double flake = fbm(u, v, 16, 7);
  if (glaze > 0 && flake > 0.68) glaze = 0.0;
  double relief = 0.0;
  // incised outlines at the band edges (black-figure incision)
  for (double edge : {0.09, 0.20, 0.225, 0.255, 0.28, 0.30, 0.36, 0.66, 0.68, 0.74}) {
    const double d = std::abs(v - edge) / 0.0025;
    if (d < 1.0) relief -= 0.08 * (1.0 - d * d);
  }
  // pitting and the wheel's throwing ridges
  const double pits = value_noise(u * 220, v * 140, 220, 3);
  if (pits > 0.93) relief -= 0.06 * (pits - 0.93) / 0.07;
  relief += 0.015 * std::sin(v * 2 * pi * 60.0);
  return {glaze, relief};
}

}  // namespace

std::size_t PolyMesh::triangle_count() const {
  std::size_t count = 0;
  for (int32_t size : face_sizes) count += static_cast<std::size_t>(size - 2);
  return count;
}

Status sample_vessel_layer(int layer, int segments, int rings, PolyMesh& out) {
  if (layer < 0 || layer > 2) return Status::invalid("sample vessel: layer must be 0, 1 or 2");
  if (segments < 8 || rings < 4 || segments > 8192 || rings > 8192)
    return Status::invalid("sample vessel: segments must be 8..8192 and rings 4..8192");
  // coating 4 mm, clay core 9 mm below the surface: the offset profile must not fold at the
  // lip, which is under 20 mm thick (Validate Layers finds such folds as self-intersections)
  static const double depth[3] = {0.0, 0.004, 0.009};
  std::vector<double> v;
  const std::vector<ProfilePoint> profile = vessel_rings(rings, depth[layer], v);
  auto point = [&](int i, int j) -> std::array<double, 3> {
    const double theta = 2 * pi * j / segments;
    return {profile[i].r * std::cos(theta), profile[i].r * std::sin(theta), profile[i].z};
  };
  grid_solid(rings, segments, point, v, out);
  return {};
}

Status sample_plate_layer(int layer, int detail, PolyMesh& out) {
  if (layer < 0 || layer > 2) return Status::invalid("sample plates: layer must be 0, 1 or 2");
  if (detail < 0 || detail > 2) return Status::invalid("sample plates: detail must be 0, 1 or 2");
  // 2 * segments * (rings - 1) triangles per plate: 55 x 141, doubled per level
  const int segments = 55 << detail, rings = 141 * (1 << detail) + 1;
  static const double axes[3][3] = {{0.30, 0.20, 0.040}, {0.285, 0.188, 0.028}, {0.27, 0.176, 0.016}};
  const double* a = axes[layer];
  const double e_lat = 0.25, e_lon = 0.3;  // superellipsoid exponents: a flat slab with rounded edges
  auto spow = [](double c, double e) { return (c < 0 ? -1.0 : 1.0) * std::pow(std::abs(c), e); };
  std::vector<double> v(rings + 1);
  for (int i = 0; i <= rings; ++i) v[i] = double(i) / rings;
  auto point = [&](int i, int j) -> std::array<double, 3> {
    const double lat = -pi / 2 + pi * i / rings, lon = 2 * pi * j / segments;
    const double cl = (i == 0 || i == rings) ? 0.0 : spow(std::cos(lat), e_lat);
    return {a[0] * cl * spow(std::cos(lon), e_lon), a[1] * cl * spow(std::sin(lon), e_lon),
            a[2] * spow(std::sin(lat), e_lat)};
  };
  grid_solid(rings, segments, point, v, out);
  return {};
}

Status sample_vessel_texture(SampleTexture kind, int width, int height, std::vector<float>& rgba) {
  STRATA_TRY(check_image_size(width, height, "sample texture"));
  const std::size_t n = static_cast<std::size_t>(width) * height;
  if (kind == SampleTexture::base_color) {
    rgba.assign(n * 4, 1.0f);
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        const double u = (x + 0.5) / width, v = (y + 0.5) / height;
        const VesselSurface s = vessel_surface(u, v);
        const double grime = 0.75 + 0.25 * fbm(u, v, 8, 11);
        const double clay[3] = {0.80, 0.45, 0.25}, glaze[3] = {0.07, 0.055, 0.05};
        float* px = rgba.data() + (static_cast<std::size_t>(y) * width + x) * 4;
        for (int c = 0; c < 3; ++c) {
          const double linear = (s.glaze * glaze[c] + (1 - s.glaze) * clay[c]) * grime;
          // store sRGB-encoded values, as an 8-bit sRGB image in Blender holds them
          const double encoded = linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1 / 2.4) - 0.055;
          px[c] = static_cast<float>(std::round(std::clamp(encoded, 0.0, 1.0) * 255.0) / 255.0);
        }
      }
    }
    return {};
  }
  std::vector<float> relief(n);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      relief[static_cast<std::size_t>(y) * width + x] =
          static_cast<float>(vessel_surface((x + 0.5) / width, (y + 0.5) / height).relief);
  // the texture spans the circumference (~1.4 m) by the profile (~0.9 m); relief is in mm
  return height_to_normal(relief.data(), width, height, 1400.0 / width, 900.0 / height, 6.0, rgba);
}

}  // namespace strata

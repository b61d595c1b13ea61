// Clipping a mesh against oriented box windows, keeping inside and outside pieces (paper §3.3).
#include "strata/clip.hpp"
#include "strata/edge_check.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <unordered_map>

namespace strata {
namespace {

constexpr int max_polygon = 16;  // a triangle cut by six planes has at most 9 corners

struct Corner {
  int32_t v;
  float uv[2];
  float n[3];
};

struct Tri {
  Corner c[3];
  int32_t material;
  uint64_t windows;
};

struct Polygon {
  int size = 0;
  Corner c[max_polygon];
  void push(const Corner& corner) {
    if (size < max_polygon) c[size++] = corner;
  }
};

// split points are shared by every triangle on an edge: keyed by (lower id, higher id, plane)
struct SplitKey {
  int32_t lo, hi, plane;
  bool operator==(const SplitKey& o) const { return lo == o.lo && hi == o.hi && plane == o.plane; }
};
struct SplitKeyHash {
  std::size_t operator()(const SplitKey& k) const {
    uint64_t h = uint64_t(uint32_t(k.lo)) * 0x9E3779B97F4A7C15ull;
    h ^= (uint64_t(uint32_t(k.hi)) + 0x7F4A7C159E3779B9ull + (h << 6) + (h >> 2));
    h ^= (uint64_t(uint32_t(k.plane)) * 0xC2B2AE3D27D4EB4Full) + (h << 6) + (h >> 2);
    return std::size_t(h);
  }
};
struct Split {
  int32_t v;
  double t;  // parameter from lo to hi
};

void invert_affine(const double m[3][4], double out[3][4], double& det) {
  const double a = m[0][0], b = m[0][1], c = m[0][2];
  const double d = m[1][0], e = m[1][1], f = m[1][2];
  const double g = m[2][0], h = m[2][1], i = m[2][2];
  det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g);
  const double inv = det != 0.0 ? 1.0 / det : 0.0;
  const double r[3][3] = {{(e * i - f * h) * inv, (c * h - b * i) * inv, (b * f - c * e) * inv},
                          {(f * g - d * i) * inv, (a * i - c * g) * inv, (c * d - a * f) * inv},
                          {(d * h - e * g) * inv, (b * g - a * h) * inv, (a * e - b * d) * inv}};
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) out[row][col] = r[row][col];
    out[row][3] = -(r[row][0] * m[0][3] + r[row][1] * m[1][3] + r[row][2] * m[2][3]);
  }
}

void to_local(const ClipWindow& w, const double* p, double* l) {
  for (int r = 0; r < 3; ++r) l[r] = w.to_local[r][0] * p[0] + w.to_local[r][1] * p[1] + w.to_local[r][2] * p[2] + w.to_local[r][3];
}

// plane p of the cube: axis p/2, +1 face for even p, -1 face for odd p; d > 0 is outside
inline double plane_distance(const double* local, int p) {
  const double x = local[p >> 1];
  return (p & 1) ? -1.0 - x : x - 1.0;
}

// -1 strictly inside, 0 on the plane (within eps), +1 strictly outside
inline int classify(double d, double eps) { return d > eps ? 1 : (d < -eps ? -1 : 0); }

class WindowClipper {
public:
  // (the window itself is already in locals: each vertex in the window's own frame)
  WindowClipper(int window_index, double eps, std::vector<double>& positions, std::vector<double>& locals,
                bool has_uvs, bool has_normals)
      : window_index_(window_index), eps_(eps), positions_(positions), locals_(locals),
        has_uvs_(has_uvs), has_normals_(has_normals) {}

  // outcode bits: bit p = strictly outside plane p, bit 8+p = strictly inside plane p
  uint32_t code(int32_t v) const {
    const double* l = &locals_[std::size_t(v) * 3];
    uint32_t c = 0;
    for (int p = 0; p < 6; ++p) {
      const int k = classify(plane_distance(l, p), eps_);
      if (k > 0) c |= 1u << p;
      else if (k < 0) c |= 1u << (8 + p);
    }
    return c;
  }

  std::size_t split_vertices = 0;

  // appends the pieces of `tri` to `out`; returns true when the triangle was cut
  bool clip(const Tri& tri, std::vector<Tri>& out) {
    const uint64_t bit = uint64_t(1) << window_index_;
    const uint32_t c0 = code(tri.c[0].v), c1 = code(tri.c[1].v), c2 = code(tri.c[2].v);
    const uint32_t any_out = (c0 | c1 | c2) & 0x3Fu;
    const uint32_t any_in = ((c0 | c1 | c2) >> 8) & 0x3Fu;
    if (any_out == 0) {  // trivial accept: nothing strictly outside any plane
      out.push_back(tri);
      out.back().windows |= bit;
      return false;
    }
    if ((any_out & ~any_in) != 0) {  // trivial reject: one plane has every vertex out or on
      out.push_back(tri);
      return false;
    }
    Polygon inside;
    for (int k = 0; k < 3; ++k) inside.push(tri.c[k]);
    for (int p = 0; p < 6; ++p) {
      int cls[max_polygon];
      bool has_out = false, has_in = false;
      for (int k = 0; k < inside.size; ++k) {
        cls[k] = classify(plane_distance(&locals_[std::size_t(inside.c[k].v) * 3], p), eps_);
        has_out |= cls[k] > 0;
        has_in |= cls[k] < 0;
      }
      if (!has_out) continue;
      if (!has_in) {  // the rest lies outside this plane
        emit_fan(inside, tri, false, out);
        return true;
      }
      Polygon in_part, out_part;
      for (int k = 0; k < inside.size; ++k) {
        const int next = (k + 1) % inside.size;
        if (cls[k] <= 0) in_part.push(inside.c[k]);
        if (cls[k] >= 0) out_part.push(inside.c[k]);
        if (cls[k] * cls[next] < 0) {
          const Corner s = split(inside.c[k], inside.c[next], p);
          in_part.push(s);
          out_part.push(s);
        }
      }
      emit_fan(out_part, tri, false, out);
      inside = in_part;
    }
    emit_fan(inside, tri, true, out);
    return true;
  }

  // an edge split in one triangle but kept whole by its neighbour (rejected, or finished on a
  // plane it lies in) would leave a T-junction: split the neighbour at the same points
  std::size_t repair_t_junctions(std::vector<Tri>& tris, std::vector<uint32_t>& origin,
                                 std::vector<uint8_t>& was_split) const {
    if (edge_splits_.empty()) return 0;
    std::size_t repaired = 0;
    std::vector<Tri> work;
    const std::size_t original = tris.size();
    for (std::size_t i = 0; i < original; ++i) {
      if (!has_split_edge(tris[i])) continue;
      ++repaired;
      was_split[origin[i]] = 1;
      work.assign(1, tris[i]);
      bool first = true;
      while (!work.empty()) {
        Tri t = work.back();
        work.pop_back();
        int edge = -1;
        const EdgeSplit* es = nullptr;
        for (int k = 0; k < 3 && edge < 0; ++k) {
          es = find_split(t.c[k].v, t.c[(k + 1) % 3].v);
          if (es) edge = k;
        }
        if (edge < 0) {
          if (first) tris[i] = t;
          else {
            tris.push_back(t);
            origin.push_back(origin[i]);
          }
          first = false;
          continue;
        }
        const Corner& a = t.c[edge];
        const Corner& b = t.c[(edge + 1) % 3];
        const Corner& c = t.c[(edge + 2) % 3];
        const bool a_is_lo = a.v == es->lo;
        const Corner s = interpolate(a_is_lo ? a : b, a_is_lo ? b : a, es->v, es->t);
        Tri t1 = t, t2 = t;
        t1.c[0] = a; t1.c[1] = s; t1.c[2] = c;
        t2.c[0] = s; t2.c[1] = b; t2.c[2] = c;
        work.push_back(t1);
        work.push_back(t2);
      }
    }
    return repaired;
  }

private:
  struct EdgeSplit {
    int32_t v;   // the split vertex
    int32_t lo;  // the endpoint t is measured from
    double t;
  };
  static uint64_t edge_key(int32_t a, int32_t b) {
    const uint32_t lo = uint32_t(std::min(a, b)), hi = uint32_t(std::max(a, b));
    return uint64_t(lo) << 32 | hi;
  }
  const EdgeSplit* find_split(int32_t a, int32_t b) const {
    auto it = edge_splits_.find(edge_key(a, b));
    return it == edge_splits_.end() ? nullptr : &it->second;
  }
  bool has_split_edge(const Tri& t) const {
    for (int k = 0; k < 3; ++k)
      if (find_split(t.c[k].v, t.c[(k + 1) % 3].v)) return true;
    return false;
  }

  bool lexicographic_less(int32_t a, int32_t b) const {
    const double* pa = &positions_[std::size_t(a) * 3];
    const double* pb = &positions_[std::size_t(b) * 3];
    for (int i = 0; i < 3; ++i)
      if (pa[i] != pb[i]) return pa[i] < pb[i];
    return a < b;
  }

  void emit_fan(const Polygon& poly, const Tri& source, bool is_inside, std::vector<Tri>& out) const {
    for (int k = 1; k + 1 < poly.size; ++k) {
      Tri t;
      t.c[0] = poly.c[0];
      t.c[1] = poly.c[k];
      t.c[2] = poly.c[k + 1];
      t.material = source.material;
      t.windows = source.windows | (is_inside ? uint64_t(1) << window_index_ : 0);
      out.push_back(t);
    }
  }

  // canonical edge order: neighbours must split at bit-identical points
  Corner split(const Corner& a, const Corner& b, int p) {
    // by coordinates, so duplicated vertices (a triangle soup) split at the same points too
    const bool a_low = lexicographic_less(a.v, b.v);
    const Corner& lo = a_low ? a : b;
    const Corner& hi = a_low ? b : a;
    const SplitKey key{lo.v, hi.v, window_index_ * 6 + p};
    auto found = splits_.find(key);
    Split s;
    if (found != splits_.end()) {
      s = found->second;
    } else {
      const double* llo = &locals_[std::size_t(lo.v) * 3];
      const double* lhi = &locals_[std::size_t(hi.v) * 3];
      const double dlo = plane_distance(llo, p), dhi = plane_distance(lhi, p);
      s.t = dlo / (dlo - dhi);
      s.v = static_cast<int32_t>(positions_.size() / 3);
      double pos[3], loc[3];
      for (int i = 0; i < 3; ++i) {
        const double plo = positions_[std::size_t(lo.v) * 3 + i], phi = positions_[std::size_t(hi.v) * 3 + i];
        pos[i] = plo + s.t * (phi - plo);
        loc[i] = llo[i] + s.t * (lhi[i] - llo[i]);
      }
      loc[p >> 1] = (p & 1) ? -1.0 : 1.0;  // exactly on the plane it was made on
      positions_.insert(positions_.end(), pos, pos + 3);
      locals_.insert(locals_.end(), loc, loc + 3);
      splits_.emplace(key, s);
      edge_splits_.emplace(edge_key(lo.v, hi.v), EdgeSplit{s.v, lo.v, s.t});
      ++split_vertices;
    }
    return interpolate(lo, hi, s.v, s.t);
  }

  Corner interpolate(const Corner& lo, const Corner& hi, int32_t v, double t) const {
    Corner c;
    c.v = v;
    if (has_uvs_) {
      for (int i = 0; i < 2; ++i) c.uv[i] = float(double(lo.uv[i]) + t * (double(hi.uv[i]) - double(lo.uv[i])));
    } else {
      c.uv[0] = c.uv[1] = 0.0f;
    }
    if (has_normals_) {
      double n[3], len = 0.0;
      for (int i = 0; i < 3; ++i) {
        n[i] = double(lo.n[i]) + t * (double(hi.n[i]) - double(lo.n[i]));
        len += n[i] * n[i];
      }
      len = std::sqrt(len);
      for (int i = 0; i < 3; ++i) c.n[i] = float(len > 0.0 ? n[i] / len : n[i]);
    } else {
      c.n[0] = c.n[1] = c.n[2] = 0.0f;
    }
    return c;
  }

  int window_index_;
  double eps_;
  std::vector<double>& positions_;
  std::vector<double>& locals_;
  bool has_uvs_, has_normals_;
  std::unordered_map<SplitKey, Split, SplitKeyHash> splits_;
  std::unordered_map<uint64_t, EdgeSplit> edge_splits_;
};

std::string window_name(const std::vector<std::string>& names, std::size_t i) {
  return i < names.size() && !names[i].empty() ? "window '" + names[i] + "'" : "window " + std::to_string(i);
}

}  // namespace

Status make_windows(const float* matrices, std::size_t count, const std::vector<std::string>& names,
                    std::vector<ClipWindow>& out) {
  out.clear();
  if (count > max_windows)
    return Status::invalid("windows: " + std::to_string(count) + " windows given, at most " +
                           std::to_string(max_windows) + " are supported");
  if (count > 0 && !matrices) return Status::invalid("windows: matrices are missing");
  for (std::size_t i = 0; i < count; ++i) {
    const float* m = matrices + i * 16;
    const std::string what = window_name(names, i);
    for (int k = 0; k < 16; ++k)
      if (!std::isfinite(m[k])) return Status::invalid(what + ": its matrix has a non-finite value (NaN or Inf)");
    if (std::fabs(m[12]) > 1e-6f || std::fabs(m[13]) > 1e-6f || std::fabs(m[14]) > 1e-6f ||
        std::fabs(m[15] - 1.0f) > 1e-6f)
      return Status::invalid(what + ": its matrix is not affine (bottom row must be 0 0 0 1)");
    ClipWindow w;
    w.name = i < names.size() ? names[i] : "window " + std::to_string(i);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) w.to_world[r][c] = m[r * 4 + c];
    double scale_product = 1.0;
    for (int c = 0; c < 3; ++c) {
      const double len = std::sqrt(w.to_world[0][c] * w.to_world[0][c] + w.to_world[1][c] * w.to_world[1][c] +
                                   w.to_world[2][c] * w.to_world[2][c]);
      w.half_extent[c] = len;
      scale_product *= len;
    }
    double det = 0.0;
    invert_affine(w.to_world, w.to_local, det);
    const double largest = std::max({w.half_extent[0], w.half_extent[1], w.half_extent[2]});
    if (!(scale_product > 0.0) || std::min({w.half_extent[0], w.half_extent[1], w.half_extent[2]}) <= 1e-9 * std::max(1.0, largest) ||
        std::fabs(det) <= 1e-9 * scale_product)
      return Status::invalid(what + ": the box is flat or has zero scale (scale or display size 0 on some axis); "
                                    "give it a size on all three axes");
    out.push_back(w);
  }
  return {};
}

bool inset_window(const ClipWindow& window, int layer_index, double inset, ClipWindow& out) {
  out = window;
  const double shrink = double(layer_index) * inset;
  if (shrink == 0.0) return true;
  for (int c = 0; c < 3; ++c) {
    const double h = window.half_extent[c];
    const double target = h - shrink;
    if (!(target > 1e-9 * h)) return false;
    const double f = target / h;
    for (int r = 0; r < 3; ++r) out.to_world[r][c] = window.to_world[r][c] * f;
    out.half_extent[c] = target;
  }
  double det = 0.0;
  invert_affine(out.to_world, out.to_local, det);
  return true;
}

double window_outside_measure(const ClipWindow& window, const float* world_point) {
  const double p[3] = {world_point[0], world_point[1], world_point[2]};
  double l[3];
  to_local(window, p, l);
  return std::max({std::fabs(l[0]), std::fabs(l[1]), std::fabs(l[2])}) - 1.0;
}

Status clip_mesh(const MeshView& mesh, const std::vector<ClipWindow>& windows, ClippedMesh& out, ClipStats& stats,
                 Progress* progress, double progress_from, double progress_to) {
  out = ClippedMesh{};
  stats = ClipStats{};
  stats.triangles_in = mesh.triangle_count;
  if (windows.size() > max_windows) return Status::invalid("too many windows");
  const bool has_uvs = mesh.has_uvs(), has_normals = mesh.has_normals();

  std::vector<double> positions(mesh.vertex_count * 3);
  double max_coord = 0.0;
  for (std::size_t i = 0; i < mesh.vertex_count * 3; ++i) {
    positions[i] = mesh.positions[i];
    if (!std::isfinite(positions[i]))
      return Status::invalid("vertex " + std::to_string(i / 3) + " has a non-finite coordinate (NaN or Inf)");
    max_coord = std::max(max_coord, std::fabs(positions[i]));
  }

  // duplicated vertices (a triangle soup, unmerged seams) are keyed as one, so they split alike
  const std::vector<uint32_t> canonical = weld_vertices(mesh.positions, mesh.vertex_count);
  std::vector<Tri> tris(mesh.triangle_count), next;
  for (std::size_t t = 0; t < mesh.triangle_count; ++t) {
    Tri& tri = tris[t];
    for (int k = 0; k < 3; ++k) {
      Corner& c = tri.c[k];
      c.v = static_cast<int32_t>(canonical[mesh.vertex(t, k)]);
      const std::size_t l = mesh.loop(t, k);
      if (has_uvs) {
        c.uv[0] = mesh.loop_uvs[l * 2];
        c.uv[1] = mesh.loop_uvs[l * 2 + 1];
      } else {
        c.uv[0] = c.uv[1] = 0.0f;
      }
      if (has_normals) std::memcpy(c.n, mesh.loop_normals + l * 3, sizeof c.n);
      else c.n[0] = c.n[1] = c.n[2] = 0.0f;
    }
    tri.material = mesh.tri_materials ? mesh.tri_materials[t] : 0;
    tri.windows = 0;
  }

  std::vector<uint8_t> was_split(mesh.triangle_count, 0);
  std::vector<uint32_t> origin(mesh.triangle_count), next_origin;
  for (std::size_t t = 0; t < origin.size(); ++t) origin[t] = static_cast<uint32_t>(t);

  std::vector<double> locals;
  const double span = progress_to - progress_from;
  for (std::size_t w = 0; w < windows.size(); ++w) {
    const ClipWindow& window = windows[w];
    const double min_half = std::min({window.half_extent[0], window.half_extent[1], window.half_extent[2]});
    // on-plane tolerance in local units: a few float ulps of the largest coordinate, so that
    // no split point lands within float rounding of an input vertex
    const double eps = std::max(1e-7, 8.0 * FLT_EPSILON * (max_coord + 1.0) / min_half);
    const std::size_t nv = positions.size() / 3;
    locals.resize(nv * 3);
    for (std::size_t v = 0; v < nv; ++v) to_local(window, &positions[v * 3], &locals[v * 3]);

    WindowClipper clipper(static_cast<int>(w), eps, positions, locals, has_uvs, has_normals);
    next.clear();
    next.reserve(tris.size() + tris.size() / 8);
    next_origin.clear();
    next_origin.reserve(tris.size() + tris.size() / 8);
    for (std::size_t t = 0; t < tris.size(); ++t) {
      if ((t & 0xFFFF) == 0 &&
          !Progress::step(progress, progress_from + span * (double(w) + double(t) / double(tris.size())) /
                                                       double(windows.size())))
        return Status::cancelled();
      const std::size_t before = next.size();
      if (clipper.clip(tris[t], next)) was_split[origin[t]] = 1;
      next_origin.insert(next_origin.end(), next.size() - before, origin[t]);
    }
    clipper.repair_t_junctions(next, next_origin, was_split);
    stats.split_vertices += clipper.split_vertices;
    tris.swap(next);
    origin.swap(next_origin);
  }
  for (uint8_t s : was_split) stats.split_triangles += s;

  const std::size_t nv = positions.size() / 3;
  if (nv > std::size_t(INT32_MAX)) return Status::memory("the clipped mesh has more than 2^31 vertices");
  out.positions.resize(nv * 3);
  for (std::size_t i = 0; i < nv * 3; ++i) out.positions[i] = static_cast<float>(positions[i]);
  const std::size_t nt = tris.size();
  out.tri_vertices.resize(nt * 3);
  if (has_uvs) out.corner_uvs.resize(nt * 6);
  if (has_normals) out.corner_normals.resize(nt * 9);
  out.tri_materials.resize(nt);
  out.tri_windows.resize(nt);
  for (std::size_t t = 0; t < nt; ++t) {
    const Tri& tri = tris[t];
    for (int k = 0; k < 3; ++k) {
      out.tri_vertices[t * 3 + k] = tri.c[k].v;
      if (has_uvs) {
        out.corner_uvs[t * 6 + k * 2] = tri.c[k].uv[0];
        out.corner_uvs[t * 6 + k * 2 + 1] = tri.c[k].uv[1];
      }
      if (has_normals) std::memcpy(&out.corner_normals[t * 9 + k * 3], tri.c[k].n, sizeof tri.c[k].n);
    }
    out.tri_materials[t] = tri.material;
    out.tri_windows[t] = tri.windows;
    stats.inside_triangles += tri.windows != 0;
  }
  stats.triangles_out = nt;
  Progress::step(progress, progress_to);
  return {};
}

}  // namespace strata

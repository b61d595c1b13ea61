// The cut of a mesh by a plane: exact triangle/plane crossings joined end to end into loops.
#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "strata/edge_check.hpp"
#include "section_internal.hpp"
#include "strata/section.hpp"

namespace strata {
namespace {

using section_detail::crossing;
using section_detail::edge_key;

struct Segment {
  uint64_t from, to;  // the crossings' edges
  double from_point[3], to_point[3];
};

void finish_loop(const SectionPlane& plane, double scale, SectionLoop& loop) {
  // consecutive equal points come from cuts through a vertex: one point each
  std::vector<double> pts;
  std::vector<uint64_t> edges;
  const std::size_t n = loop.points.size() / 3;
  for (std::size_t i = 0; i < n; ++i) {
    const double* p = &loop.points[i * 3];
    if (!pts.empty() && std::equal(p, p + 3, pts.end() - 3)) continue;
    pts.insert(pts.end(), p, p + 3);
    edges.push_back(loop.edges[i]);
  }
  if (loop.closed && pts.size() > 3 && std::equal(pts.begin(), pts.begin() + 3, pts.end() - 3)) {
    pts.resize(pts.size() - 3);
    edges.pop_back();
  }
  loop.points = std::move(pts);
  loop.edges = std::move(edges);
  const std::size_t m = loop.points.size() / 3;
  loop.points_mm.resize(m * 2);
  for (std::size_t i = 0; i < m; ++i) {
    const double d[3] = {loop.points[i * 3] - plane.origin[0], loop.points[i * 3 + 1] - plane.origin[1],
                         loop.points[i * 3 + 2] - plane.origin[2]};
    loop.points_mm[i * 2] = (d[0] * plane.u[0] + d[1] * plane.u[1] + d[2] * plane.u[2]) * scale;
    loop.points_mm[i * 2 + 1] = (d[0] * plane.v[0] + d[1] * plane.v[1] + d[2] * plane.v[2]) * scale;
  }
  loop.length_mm = 0.0;
  loop.area_mm2 = 0.0;
  const std::size_t segments = loop.closed ? m : (m > 0 ? m - 1 : 0);
  for (std::size_t i = 0; i < segments; ++i) {
    const std::size_t j = (i + 1) % m;
    const double* a = &loop.points[i * 3];
    const double* b = &loop.points[j * 3];
    loop.length_mm += std::sqrt((b[0] - a[0]) * (b[0] - a[0]) + (b[1] - a[1]) * (b[1] - a[1]) +
                                (b[2] - a[2]) * (b[2] - a[2])) * scale;
    if (loop.closed)
      loop.area_mm2 += 0.5 * (loop.points_mm[i * 2] * loop.points_mm[j * 2 + 1] -
                              loop.points_mm[j * 2] * loop.points_mm[i * 2 + 1]);
  }
}

}  // namespace

std::size_t SectionCut::closed_loops() const {
  return std::size_t(std::count_if(loops.begin(), loops.end(), [](const SectionLoop& l) { return l.closed; }));
}

bool SectionResult::empty() const {
  for (const SectionLayer& l : layers)
    if (!l.cut.loops.empty()) return false;
  return true;
}

Status make_section_plane(const float* m, const std::string& what, SectionPlane& out) {
  out = SectionPlane{};
  if (!m) return Status::invalid(what + ": its matrix is missing");
  for (int k = 0; k < 16; ++k)
    if (!std::isfinite(m[k])) return Status::invalid(what + ": its matrix has a non-finite value (NaN or Inf)");
  if (std::fabs(m[12]) > 1e-6f || std::fabs(m[13]) > 1e-6f || std::fabs(m[14]) > 1e-6f || std::fabs(m[15] - 1.0f) > 1e-6f)
    return Status::invalid(what + ": its matrix is not affine (bottom row must be 0 0 0 1)");
  double axis[3][3], len[3];
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) axis[c][r] = m[r * 4 + c];
    len[c] = std::sqrt(axis[c][0] * axis[c][0] + axis[c][1] * axis[c][1] + axis[c][2] * axis[c][2]);
  }
  const double largest = std::max({len[0], len[1], len[2], 1e-30});
  static const char* const names[3] = {"X", "Y", "Z"};
  for (int c = 0; c < 3; ++c)
    if (!(len[c] > 1e-9 * std::max(1.0, largest)))
      return Status::invalid(what + ": its scale on " + names[c] +
                             " is zero, so it defines no plane and no side; give the section empty a non-zero "
                             "scale on all three axes");
  for (int r = 0; r < 3; ++r) out.origin[r] = m[r * 4 + 3];
  // X, then Y made orthogonal to it (Gram-Schmidt): the plane's 2D axes
  for (int r = 0; r < 3; ++r) out.u[r] = axis[0][r] / len[0];
  const double uy = axis[1][0] * out.u[0] + axis[1][1] * out.u[1] + axis[1][2] * out.u[2];
  double vy[3], vlen = 0.0;
  for (int r = 0; r < 3; ++r) {
    vy[r] = axis[1][r] - uy * out.u[r];
    vlen += vy[r] * vy[r];
  }
  vlen = std::sqrt(vlen);
  if (!(vlen > 1e-9 * len[1]))
    return Status::invalid(what + ": its X and Y axes are parallel (a sheared, flat matrix), so it defines no plane");
  for (int r = 0; r < 3; ++r) out.v[r] = vy[r] / vlen;
  out.n[0] = out.u[1] * out.v[2] - out.u[2] * out.v[1];
  out.n[1] = out.u[2] * out.v[0] - out.u[0] * out.v[2];
  out.n[2] = out.u[0] * out.v[1] - out.u[1] * out.v[0];
  // a mirrored empty (negative scale) still removes the side its +Z axis points to
  const double zn = axis[2][0] * out.n[0] + axis[2][1] * out.n[1] + axis[2][2] * out.n[2];
  if (std::fabs(zn) <= 1e-9 * len[2])
    return Status::invalid(what + ": its Z axis lies in its XY plane (a flat matrix), so it defines no side");
  if (zn < 0.0) {
    for (int r = 0; r < 3; ++r) {
      out.n[r] = -out.n[r];
      out.v[r] = -out.v[r];  // keep u x v = n, so outlines stay counter-clockwise seen from +Z
    }
  }
  return {};
}

Status section_mesh(const MeshView& mesh, const SectionPlane& plane, double scale, SectionCut& out) {
  out = SectionCut{};
  const std::size_t nv = mesh.vertex_count, nt = mesh.triangle_count;
  // duplicated vertices (a triangle soup, unmerged seams) are one vertex of the cut
  const std::vector<uint32_t> weld = weld_vertices(mesh.positions, nv);
  std::vector<double> d(nv);
  for (std::size_t v = 0; v < nv; ++v) d[v] = plane.distance(mesh.position(v));

  std::vector<Segment> segments;
  for (std::size_t t = 0; t < nt; ++t) {
    uint32_t w[3];
    for (int k = 0; k < 3; ++k) w[k] = weld[mesh.vertex(t, k)];
    if (w[0] == w[1] || w[1] == w[2] || w[0] == w[2]) continue;  // collapsed: no area, no cut
    bool removed[3];
    for (int k = 0; k < 3; ++k) removed[k] = d[w[k]] >= 0.0;
    if (d[w[0]] == 0.0 && d[w[1]] == 0.0 && d[w[2]] == 0.0) ++out.in_plane_triangles;
    if (removed[0] == removed[1] && removed[1] == removed[2]) continue;
    ++out.cut_triangles;
    // the cap lies on the segment's left seen from +Z: from the edge entering the kept side to
    // the edge leaving it (the kept polygon of the triangle runs the other way along the cut)
    Segment s{};
    for (int k = 0; k < 3; ++k) {
      const int j = (k + 1) % 3;
      if (removed[k] == removed[j]) continue;
      const float* p = mesh.position(w[k]);
      const float* q = mesh.position(w[j]);
      if (removed[k]) {  // removed -> kept
        s.from = edge_key(w[k], w[j]);
        crossing(p, q, d[w[k]], d[w[j]], s.from_point);
      } else {  // kept -> removed
        s.to = edge_key(w[k], w[j]);
        crossing(p, q, d[w[k]], d[w[j]], s.to_point);
      }
    }
    segments.push_back(s);
  }

  // join end to end: a closed manifold mesh starts exactly one segment at each crossing
  std::unordered_map<uint64_t, uint32_t> starting;
  std::unordered_map<uint64_t, uint32_t> ending_count;
  starting.reserve(segments.size() * 2);
  for (uint32_t i = 0; i < segments.size(); ++i) {
    if (!starting.emplace(segments[i].from, i).second) ++out.non_manifold_crossings;
    ++ending_count[segments[i].to];
  }
  std::vector<uint8_t> used(segments.size(), 0);
  auto trace = [&](uint32_t first) {
    SectionLoop loop;
    uint32_t i = first;
    bool closed = false;
    for (;;) {
      used[i] = 1;
      const Segment& s = segments[i];
      loop.points.insert(loop.points.end(), s.from_point, s.from_point + 3);
      loop.edges.push_back(s.from);
      auto next = starting.find(s.to);
      if (next == starting.end() || used[next->second]) {
        closed = next != starting.end() && next->second == first;
        if (!closed) {  // an open polyline ends at its last crossing
          loop.points.insert(loop.points.end(), s.to_point, s.to_point + 3);
          loop.edges.push_back(s.to);
        }
        break;
      }
      i = next->second;
    }
    loop.closed = closed;
    finish_loop(plane, scale, loop);
    const std::size_t m = loop.point_count();
    if ((loop.closed && m < 3) || (!loop.closed && m < 2)) {
      ++out.degenerate_loops;  // a cut that only touches the surface
      return;
    }
    out.loops.push_back(std::move(loop));
  };
  // open polylines start where no segment ends (the layer has a hole there)
  for (uint32_t i = 0; i < segments.size(); ++i)
    if (!used[i] && ending_count.find(segments[i].from) == ending_count.end()) trace(i);
  for (uint32_t i = 0; i < segments.size(); ++i)
    if (!used[i]) trace(i);
  std::stable_partition(out.loops.begin(), out.loops.end(), [](const SectionLoop& l) { return l.closed; });
  return {};
}

}  // namespace strata

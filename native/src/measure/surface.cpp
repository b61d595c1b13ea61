// The surface measured to: its triangles in a CGAL AABB tree, and the angle-weighted
// pseudo-normals (Baerentzen & Aanaes, "Signed distance computation using the angle weighted
// pseudonormal", 2005) that tell on which side of it a point lies.
#include <cmath>
#include <cstring>
#include <numeric>

#include "measure_internal.hpp"

namespace strata::measure {
namespace {

Point point(const MeshView& mesh, std::size_t v) {
  const float* p = mesh.position(v);
  return {p[0], p[1], p[2]};
}

Vector unit(const Vector& v) {
  const double length = std::sqrt(v.squared_length());
  return length > 0.0 ? v / length : Vector(0, 0, 0);
}

// the angle of the triangle at corner a (between a->b and a->c)
double corner_angle(const Point& a, const Point& b, const Point& c) {
  const Vector u = b - a, w = c - a;
  return std::atan2(std::sqrt(CGAL::cross_product(u, w).squared_length()), u * w);
}

bool degenerate(const Point& a, const Point& b, const Point& c) {
  return CGAL::cross_product(b - a, c - a).squared_length() == 0.0;
}

}  // namespace

Status check_positions(const MeshView& mesh, const std::string& what) {
  if (mesh.vertex_count == 0) return Status::invalid(what + " is empty (it has no vertices)");
  for (std::size_t i = 0; i < mesh.vertex_count * 3; ++i)
    if (!std::isfinite(mesh.positions[i]))
      return Status::invalid(what + " has a non-finite position (NaN or infinity) at vertex " + std::to_string(i / 3));
  return {};
}

std::vector<uint32_t> weld_vertices(const MeshView& mesh) {
  std::vector<uint32_t> order(mesh.vertex_count);
  std::iota(order.begin(), order.end(), 0u);
  auto key = [&](uint32_t v) {
    std::array<uint32_t, 3> bits;
    std::memcpy(bits.data(), mesh.position(v), sizeof bits);
    return bits;
  };
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    const auto ka = key(a), kb = key(b);
    return ka != kb ? ka < kb : a < b;
  });
  std::vector<uint32_t> weld(mesh.vertex_count);
  for (std::size_t i = 0; i < order.size(); ++i)
    weld[order[i]] = i > 0 && key(order[i]) == key(order[i - 1]) ? weld[order[i - 1]] : order[i];
  return weld;
}

std::vector<Vector> vertex_normals(const MeshView& mesh, const std::vector<uint32_t>& weld) {
  std::vector<Vector> normals(mesh.vertex_count, Vector(0, 0, 0));
  for (std::size_t t = 0; t < mesh.triangle_count; ++t) {
    const std::size_t v[3] = {mesh.vertex(t, 0), mesh.vertex(t, 1), mesh.vertex(t, 2)};
    const Point p[3] = {point(mesh, v[0]), point(mesh, v[1]), point(mesh, v[2])};
    if (degenerate(p[0], p[1], p[2])) continue;
    const Vector n = unit(CGAL::cross_product(p[1] - p[0], p[2] - p[0]));
    for (int c = 0; c < 3; ++c)
      normals[weld[v[c]]] = normals[weld[v[c]]] + corner_angle(p[c], p[(c + 1) % 3], p[(c + 2) % 3]) * n;
  }
  for (std::size_t i = 0; i < mesh.vertex_count; ++i) normals[i] = normals[weld[i]];
  return normals;
}

Status collect_surface(const MeshView& mesh, const std::string& what, Surface& out) {
  STRATA_TRY(check_positions(mesh, what));
  out.kept.reserve(mesh.triangle_count);
  out.triangles.reserve(mesh.triangle_count);
  for (std::size_t t = 0; t < mesh.triangle_count; ++t) {
    const Point a = point(mesh, mesh.vertex(t, 0)), b = point(mesh, mesh.vertex(t, 1)), c = point(mesh, mesh.vertex(t, 2));
    if (degenerate(a, b, c)) continue;
    out.triangles.emplace_back(a, b, c);
    out.kept.push_back(t);
  }
  if (out.triangles.empty())
    return Status::invalid(what + " has no triangle of non-zero area: there is no surface to measure to");
  return {};
}

void build_tree(Surface& out) {
  out.tree.rebuild(out.triangles.begin(), out.triangles.end());
  // now, not lazily under a lock in the first worker's query; no kd-tree of vertices for starting
  // bounds (CGAL's accelerate_distance_queries): each query starts from the previous vertex's
  // answer, and building it cost more than it saved
  out.tree.build();
}

void build_pseudo_normals(const MeshView& mesh, Surface& out) {
  const std::vector<std::size_t>& kept = out.kept;
  const std::vector<uint32_t> weld = weld_vertices(mesh);
  const std::vector<Vector> normals = vertex_normals(mesh, weld);
  const std::size_t n = kept.size();
  out.face_normal.resize(n);
  out.edge_normal.assign(n, {Vector(0, 0, 0), Vector(0, 0, 0), Vector(0, 0, 0)});  // each set below
  out.corner_normal.resize(n);
  // edges by their welded end points, so the two triangles of an edge find each other
  struct Edge {
    uint64_t key;
    uint32_t triangle;
    uint8_t edge;
  };
  std::vector<Edge> edges;
  edges.reserve(3 * n);
  for (std::size_t k = 0; k < n; ++k) {
    const Triangle& tri = out.triangles[k];
    out.face_normal[k] = unit(CGAL::cross_product(tri[1] - tri[0], tri[2] - tri[0]));
    for (int c = 0; c < 3; ++c) {
      const uint32_t a = weld[mesh.vertex(kept[k], c)], b = weld[mesh.vertex(kept[k], (c + 1) % 3)];
      out.corner_normal[k][c] = unit(normals[a]);
      edges.push_back({(uint64_t(std::min(a, b)) << 32) | std::max(a, b), uint32_t(k), uint8_t(c)});
    }
  }
  std::sort(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) { return x.key < y.key; });
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    Vector sum(0, 0, 0);
    for (; j < edges.size() && edges[j].key == edges[i].key; ++j) sum = sum + out.face_normal[edges[j].triangle];
    for (std::size_t e = i; e < j; ++e) out.edge_normal[edges[e].triangle][edges[e].edge] = sum;
    i = j;
  }
}

Status run_tasks(const std::vector<std::function<void()>>& tasks, unsigned threads, Progress* progress) {
  return parallel_for(
      "measuring", tasks.size(), static_cast<int>(threads),
      [&](std::size_t task, int) -> Status {
        tasks[task]();
        return {};
      },
      progress, 0.0, 0.1);
}

}  // namespace strata::measure

// Isosurfaces of CT volumes as closed layer meshes: marching tetrahedra on the Freudenthal
// decomposition, Taubin smoothing, CGAL edge-collapse decimation.
//
// Why tetrahedra and not the 256-case marching-cubes table: the 6 tetrahedra of a cell all share
// its main diagonal, so two neighbouring cells cut their common face along the same diagonal and
// the surface inside each tetrahedron (a triangle or a quad) meets its neighbours edge to edge.
// With every vertex shared through its grid edge and inside = (value >= threshold) as a strict
// two-way classification, the result is the level set of a piecewise-linear function at a regular
// value: a closed 2-manifold, with no ambiguous cases to resolve.
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Count_stop_predicate.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Edge_length_cost.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Midpoint_placement.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>

#include <algorithm>
#include <cmath>

#include "strata/volume.hpp"

namespace strata {
namespace {

// grid-edge directions from a lattice point: every edge of a Freudenthal tetrahedron is one of them
constexpr int edge_dirs[7][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 0}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}};

int dir_index(int dx, int dy, int dz) {
  for (int d = 0; d < 7; ++d)
    if (edge_dirs[d][0] == dx && edge_dirs[d][1] == dy && edge_dirs[d][2] == dz) return d;
  return -1;
}

// the 6 tetrahedra: paths 000 -> 111 along the permutations of the axes
struct Tet {
  int v[4][3];
};
std::array<Tet, 6> make_tets() {
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  std::array<Tet, 6> tets{};
  for (int t = 0; t < 6; ++t) {
    int p[3] = {0, 0, 0};
    for (int a = 0; a < 3; ++a) tets[t].v[0][a] = 0;
    for (int s = 0; s < 3; ++s) {
      p[perms[t][s]] = 1;
      for (int a = 0; a < 3; ++a) tets[t].v[s + 1][a] = p[a];
    }
  }
  return tets;
}

class Mesher {
public:
  Mesher(const Volume& v, float iso, TriMesh& out) : vol_(v), iso_(iso), out_(out), tets_(make_tets()) {
    // padded lattice: points -1 .. n in each axis
    px_ = v.nx + 2;
    py_ = v.ny + 2;
    slab_.assign(2, std::vector<int32_t>(static_cast<std::size_t>(px_) * py_ * 7, -1));
  }

  Status run(Progress* progress) {
    for (int k = -1; k < vol_.nz; ++k) {
      // slab 0 holds edges based in layer k, slab 1 in layer k + 1
      if (k > -1) {
        std::swap(slab_[0], slab_[1]);
        std::fill(slab_[1].begin(), slab_[1].end(), -1);
      }
      for (int j = -1; j < vol_.ny; ++j)
        for (int i = -1; i < vol_.nx; ++i) cell(i, j, k);
      if (!Progress::step(progress, double(k + 2) / double(vol_.nz + 1))) return Status::cancelled();
    }
    return {};
  }

private:
  float value(int i, int j, int k) const {
    if (i < 0 || j < 0 || k < 0 || i >= vol_.nx || j >= vol_.ny || k >= vol_.nz) return -HUGE_VALF;  // padding
    return vol_.at(i, j, k);
  }

  void cell(int i, int j, int k) {
    float v[2][2][2];
    int inside = 0;
    for (int c = 0; c < 8; ++c) {
      const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
      v[dx][dy][dz] = value(i + dx, j + dy, k + dz);
      inside += v[dx][dy][dz] >= iso_;
    }
    if (inside == 0 || inside == 8) return;
    for (const Tet& t : tets_) {
      int corner[4][3];
      float val[4];
      bool in[4];
      for (int a = 0; a < 4; ++a) {
        corner[a][0] = i + t.v[a][0];
        corner[a][1] = j + t.v[a][1];
        corner[a][2] = k + t.v[a][2];
        val[a] = v[t.v[a][0]][t.v[a][1]][t.v[a][2]];
        in[a] = val[a] >= iso_;
      }
      int ins[4], outs[4], ni = 0, no = 0;
      for (int a = 0; a < 4; ++a) (in[a] ? ins[ni++] : outs[no++]) = a;
      if (ni == 0 || ni == 4) continue;
      auto vertex = [&](int a, int b) { return edge_vertex(corner[a], val[a], corner[b], val[b], k); };
      double in_c[3] = {0, 0, 0}, out_c[3] = {0, 0, 0};
      for (int a = 0; a < ni; ++a)
        for (int d = 0; d < 3; ++d) in_c[d] += corner[ins[a]][d] / double(ni);
      for (int a = 0; a < no; ++a)
        for (int d = 0; d < 3; ++d) out_c[d] += corner[outs[a]][d] / double(no);
      const double outward[3] = {out_c[0] - in_c[0], out_c[1] - in_c[1], out_c[2] - in_c[2]};
      if (ni == 1 || ni == 3) {
        const int lone = ni == 1 ? ins[0] : outs[0];
        const int* others = ni == 1 ? outs : ins;
        emit(vertex(lone, others[0]), vertex(lone, others[1]), vertex(lone, others[2]), outward);
      } else {
        const int a = ins[0], b = ins[1], c = outs[0], d = outs[1];
        const int32_t ac = vertex(a, c), ad = vertex(a, d), bd = vertex(b, d), bc = vertex(b, c);
        emit(ac, ad, bd, outward);
        emit(ac, bd, bc, outward);
      }
    }
  }

  // the crossing on the grid edge p-q (p, q lattice points one Freudenthal step apart), shared
  int32_t edge_vertex(const int* p, float vp, const int* q, float vq, int cell_k) {
    const int* lo = p;
    const int* hi = q;
    float vlo = vp, vhi = vq;
    if (q[0] < p[0] || q[1] < p[1] || q[2] < p[2]) std::swap(lo, hi), std::swap(vlo, vhi);
    const int d = dir_index(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
    std::vector<int32_t>& slab = slab_[lo[2] - cell_k];
    const std::size_t key = (static_cast<std::size_t>(lo[1] + 1) * px_ + static_cast<std::size_t>(lo[0] + 1)) * 7 + d;
    if (slab[key] >= 0) return slab[key];
    // canonical order (lo -> hi) so both cells sharing the edge compute the same point
    double t;
    if (!std::isfinite(vlo) || !std::isfinite(vhi))
      t = 0.5;  // against the padding: half a voxel outside the volume
    else
      t = (double(iso_) - vlo) / (double(vhi) - vlo);
    t = std::min(0.999, std::max(0.001, t));  // never on a lattice point: no zero-length edges
    const int32_t index = static_cast<int32_t>(out_.positions.size() / 3);
    for (int a = 0; a < 3; ++a) {
      const double g = lo[a] + t * (hi[a] - lo[a]);
      out_.positions.push_back(static_cast<float>(vol_.origin[a] + g * vol_.spacing[a]));
    }
    slab[key] = index;
    return index;
  }

  void emit(int32_t a, int32_t b, int32_t c, const double outward[3]) {
    const float* pa = &out_.positions[3 * std::size_t(a)];
    const float* pb = &out_.positions[3 * std::size_t(b)];
    const float* pc = &out_.positions[3 * std::size_t(c)];
    // orientation in lattice units (spacing is positive, so signs agree with world space)
    double e1[3], e2[3];
    for (int d = 0; d < 3; ++d) {
      e1[d] = (double(pb[d]) - pa[d]) / vol_.spacing[d];
      e2[d] = (double(pc[d]) - pa[d]) / vol_.spacing[d];
    }
    const double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    const bool flip = n[0] * outward[0] + n[1] * outward[1] + n[2] * outward[2] < 0;
    out_.triangles.push_back(a);
    out_.triangles.push_back(flip ? c : b);
    out_.triangles.push_back(flip ? b : c);
  }

  const Volume& vol_;
  float iso_;
  TriMesh& out_;
  std::array<Tet, 6> tets_;
  int px_ = 0, py_ = 0;
  std::vector<std::vector<int32_t>> slab_;
};

}  // namespace

Status extract_isosurface(const Volume& volume, float threshold, TriMesh& out, Progress* progress) {
  out = TriMesh{};
  if (volume.values.size() != volume.voxel_count() || volume.voxel_count() == 0)
    return Status::invalid("volume: the values do not match the dimensions");
  if (!std::isfinite(threshold)) return Status::invalid("volume: the threshold must be a finite number");
  for (double s : volume.spacing)
    if (!(s > 0.0) || !std::isfinite(s)) return Status::invalid("volume: voxel spacing must be positive");
  Mesher mesher(volume, threshold, out);
  return mesher.run(progress);
}

Status smooth_taubin(TriMesh& mesh, int iterations, float lambda, float mu) {
  if (iterations < 0 || iterations > 1000) return Status::invalid("smoothing: iterations must be 0 to 1000");
  if (iterations == 0 || mesh.triangles.empty()) return {};
  const std::size_t nv = mesh.vertex_count();
  // unique neighbours per vertex from the triangle edges (CSR)
  std::vector<std::pair<int32_t, int32_t>> edges;
  edges.reserve(mesh.triangles.size() * 2);
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t)
    for (int c = 0; c < 3; ++c) {
      const int32_t a = mesh.triangles[3 * t + c], b = mesh.triangles[3 * t + (c + 1) % 3];
      edges.emplace_back(a, b);
      edges.emplace_back(b, a);
    }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  std::vector<std::size_t> start(nv + 1, 0);
  for (const auto& e : edges) ++start[std::size_t(e.first) + 1];
  for (std::size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<float> next(mesh.positions.size());
  auto pass = [&](float factor) {
    for (std::size_t v = 0; v < nv; ++v) {
      const std::size_t n = start[v + 1] - start[v];
      for (int a = 0; a < 3; ++a) {
        const float p = mesh.positions[3 * v + a];
        if (n == 0) {
          next[3 * v + a] = p;
          continue;
        }
        double mean = 0;
        for (std::size_t e = start[v]; e < start[v + 1]; ++e) mean += mesh.positions[3 * std::size_t(edges[e].second) + a];
        mean /= double(n);
        next[3 * v + a] = static_cast<float>(p + factor * (mean - p));
      }
    }
    mesh.positions.swap(next);
  };
  for (int it = 0; it < iterations; ++it) {
    pass(lambda);
    pass(mu);
  }
  return {};
}

Status decimate(TriMesh& mesh, std::size_t max_triangles, Progress* progress) {
  if (max_triangles == 0 || mesh.triangle_count() <= max_triangles) return {};
  if (max_triangles < 4) return Status::invalid("decimation: a closed mesh needs at least 4 triangles");
  using Kernel = CGAL::Simple_cartesian<double>;
  using Point = Kernel::Point_3;
  using SurfaceMesh = CGAL::Surface_mesh<Point>;
  SurfaceMesh sm;
  std::vector<SurfaceMesh::Vertex_index> vertices;
  vertices.reserve(mesh.vertex_count());
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v)
    vertices.push_back(sm.add_vertex(Point(mesh.positions[3 * v], mesh.positions[3 * v + 1], mesh.positions[3 * v + 2])));
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
    const auto f = sm.add_face(vertices[mesh.triangles[3 * t]], vertices[mesh.triangles[3 * t + 1]],
                               vertices[mesh.triangles[3 * t + 2]]);
    if (f == SurfaceMesh::null_face())
      return Status::invalid("decimation: the mesh is not manifold (triangle " + std::to_string(t) + ")");
  }
  if (Progress::cancelled(progress)) return Status::cancelled();
  namespace SMS = CGAL::Surface_mesh_simplification;
  // a closed triangle mesh has 3/2 edges per triangle
  SMS::Count_stop_predicate<SurfaceMesh> stop(max_triangles * 3 / 2);
  // shortest edge first, collapsed to its midpoint: an isosurface's triangles are all about a voxel
  // in size, so this evens them out; Lindstrom-Turk placement was 6x slower at 350k triangles
  SMS::edge_collapse(sm, stop,
                     CGAL::parameters::get_cost(SMS::Edge_length_cost<SurfaceMesh>())
                         .get_placement(SMS::Midpoint_placement<SurfaceMesh>()));
  sm.collect_garbage();
  TriMesh result;
  result.positions.reserve(sm.number_of_vertices() * 3);
  for (auto v : sm.vertices()) {
    const Point& p = sm.point(v);
    result.positions.push_back(float(p.x()));
    result.positions.push_back(float(p.y()));
    result.positions.push_back(float(p.z()));
  }
  for (auto f : sm.faces()) {
    for (auto v : CGAL::vertices_around_face(sm.halfedge(f), sm)) result.triangles.push_back(static_cast<int32_t>(v.idx()));
  }
  mesh = std::move(result);
  return {};
}

Status volume_layers(const Volume& volume, const std::vector<float>& thresholds, const LayerOptions& options,
                     std::vector<VolumeLayer>& out, Progress* progress) {
  out.clear();
  if (thresholds.empty()) return Status::invalid("thresholds: give at least one density threshold");
  if (thresholds.size() > 64) return Status::invalid("thresholds: at most 64 layers");
  std::vector<float> sorted = thresholds;
  for (float t : sorted)
    if (!std::isfinite(t)) return Status::invalid("thresholds: every threshold must be a finite number");
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 1; i < sorted.size(); ++i)
    if (sorted[i] == sorted[i - 1])
      return Status::invalid("thresholds: " + std::to_string(sorted[i]) + " is given twice; each material needs its own");
  const double n = double(sorted.size());
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    VolumeLayer layer;
    layer.threshold = sorted[i];
    STRATA_TRY(extract_isosurface(volume, sorted[i], layer.mesh, nullptr));
    if (layer.mesh.triangles.empty())
      return Status::invalid("threshold " + std::to_string(sorted[i]) +
                             ": no voxel reaches it, so that layer would be empty");
    if (!Progress::step(progress, (i + 0.5) / n)) return Status::cancelled();
    STRATA_TRY(smooth_taubin(layer.mesh, options.smooth_iterations));
    STRATA_TRY(decimate(layer.mesh, options.max_triangles, nullptr));
    out.push_back(std::move(layer));
    if (!Progress::step(progress, (i + 1) / n)) return Status::cancelled();
  }
  return {};
}

}  // namespace strata

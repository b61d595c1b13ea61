// Layer validation with CGAL: topology from a welded triangle soup, orientation with
// Polygon_mesh_processing::is_outward_oriented, intersections with Box_intersection_d and exact
// triangle predicates, nesting with Side_of_triangle_mesh.
//
// The self-intersection test is CGAL's own (PMP::self_intersections' rules for triangles that share
// an edge or a vertex), run on the soup rather than on a Surface_mesh so that non-manifold layers are
// tested too, and with a callback that stops at a pair bound, a time budget or a cancel.
#include "strata/validate.hpp"
#include "strata/workers.hpp"

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/box_intersection_d.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <mutex>
#include <numeric>
#include <unordered_map>

namespace strata {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using Segment = Kernel::Segment_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;
using Tri = std::array<uint32_t, 3>;
using Box =
    CGAL::Box_intersection_d::Box_with_info_d<double, 3, uint32_t, CGAL::Box_intersection_d::ID_FROM_BOX_ADDRESS>;
using Clock = std::chrono::steady_clock;

// raised inside CGAL's box callbacks to stop a count early; never leaves this file
struct StopCount {};

constexpr std::ptrdiff_t box_cutoff = 2000;  // CGAL's own choice in PMP::self_intersections

struct Soup {
  std::vector<Point> points;  // welded
  std::vector<Tri> tris;      // non-degenerate triangles only
  std::size_t degenerate = 0;
};

struct Analysed {
  Soup soup;
  LayerValidation report;
  std::vector<uint32_t> component;    // per triangle of soup.tris
  std::unique_ptr<SurfaceMesh> mesh;  // only for closed, manifold, consistently oriented layers
  double bbox_volume = 0.0;
  // validate_layers counts them in a task of their own, beside the topology's
  std::size_t self_intersections = 0;
  bool self_intersections_complete = true;
};

uint32_t float_bits(float f) {
  if (f == 0.0f) f = 0.0f;  // -0 and +0 weld
  uint32_t bits;
  std::memcpy(&bits, &f, sizeof bits);
  return bits;
}

struct KeyHash {
  std::size_t operator()(const std::array<uint32_t, 3>& k) const {
    uint64_t h = 1469598103934665603ull;
    for (uint32_t v : k) h = (h ^ v) * 1099511628211ull;
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
};

// welds bit-identical positions, drops triangles with a repeated vertex, a non-finite corner or zero area
Soup weld(const MeshView& mesh) {
  Soup soup;
  std::vector<int64_t> remap(mesh.vertex_count, -1);
  std::unordered_map<std::array<uint32_t, 3>, uint32_t, KeyHash> index;
  index.reserve(mesh.vertex_count);
  soup.points.reserve(mesh.vertex_count);
  soup.tris.reserve(mesh.triangle_count);
  auto welded = [&](std::size_t v) -> int64_t {
    if (remap[v] >= 0) return remap[v];
    const float* p = mesh.position(v);
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) return -1;
    const std::array<uint32_t, 3> key{float_bits(p[0]), float_bits(p[1]), float_bits(p[2])};
    auto [it, inserted] = index.emplace(key, static_cast<uint32_t>(soup.points.size()));
    if (inserted) soup.points.emplace_back(p[0], p[1], p[2]);
    remap[v] = it->second;
    return it->second;
  };
  for (std::size_t t = 0; t < mesh.triangle_count; ++t) {
    const int64_t a = welded(mesh.vertex(t, 0)), b = welded(mesh.vertex(t, 1)), c = welded(mesh.vertex(t, 2));
    if (a < 0 || b < 0 || c < 0 || a == b || b == c || a == c ||
        CGAL::collinear(soup.points[a], soup.points[b], soup.points[c])) {
      ++soup.degenerate;
      continue;
    }
    soup.tris.push_back({uint32_t(a), uint32_t(b), uint32_t(c)});
  }
  return soup;
}

struct UnionFind {
  std::vector<uint32_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  uint32_t find(uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(uint32_t a, uint32_t b) {
    a = find(a), b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

int corner_of(const Tri& t, uint32_t v) {
  return t[0] == v ? 0 : (t[1] == v ? 1 : 2);
}

// border / non-manifold / inconsistent edges, non-manifold vertices, components
void analyse_topology(Analysed& a) {
  const Soup& soup = a.soup;
  LayerValidation& r = a.report;
  const std::size_t n = soup.tris.size();
  struct Edge {
    uint64_t key;  // (min << 32) | max
    uint32_t tri;
    bool forward;  // the triangle runs min -> max
  };
  std::vector<Edge> edges;
  edges.reserve(n * 3);
  for (uint32_t t = 0; t < n; ++t) {
    for (int c = 0; c < 3; ++c) {
      const uint32_t u = soup.tris[t][c], v = soup.tris[t][(c + 1) % 3];
      const uint32_t lo = std::min(u, v), hi = std::max(u, v);
      edges.push_back({(uint64_t(lo) << 32) | hi, t, u < v});
    }
  }
  std::sort(edges.begin(), edges.end(),
            [](const Edge& x, const Edge& y) { return x.key != y.key ? x.key < y.key : x.tri < y.tri; });
  UnionFind faces(n), corners(n * 3);
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j].key == edges[i].key) ++j;
    const std::size_t count = j - i;
    if (count == 1) ++r.border_edges;
    if (count >= 3) ++r.non_manifold_edges;
    if (count == 2 && edges[i].forward == edges[i + 1].forward) ++r.inconsistent_edges;
    const uint32_t lo = uint32_t(edges[i].key >> 32), hi = uint32_t(edges[i].key & 0xffffffffu);
    for (std::size_t k = i + 1; k < j; ++k) {
      const uint32_t t0 = edges[i].tri, t1 = edges[k].tri;
      faces.unite(t0, t1);
      // fans around a vertex are joined through any shared edge: a bowtie stays two fans
      corners.unite(3 * t0 + corner_of(soup.tris[t0], lo), 3 * t1 + corner_of(soup.tris[t1], lo));
      corners.unite(3 * t0 + corner_of(soup.tris[t0], hi), 3 * t1 + corner_of(soup.tris[t1], hi));
    }
    i = j;
  }
  // a vertex with corners in two or more fans is non-manifold
  std::vector<std::pair<uint32_t, uint32_t>> fans;  // (vertex, fan root)
  fans.reserve(n * 3);
  for (uint32_t t = 0; t < n; ++t)
    for (int c = 0; c < 3; ++c) fans.emplace_back(soup.tris[t][c], corners.find(3 * t + c));
  std::sort(fans.begin(), fans.end());
  fans.erase(std::unique(fans.begin(), fans.end()), fans.end());
  for (std::size_t i = 1; i < fans.size(); ++i)
    if (fans[i].first == fans[i - 1].first && (i < 2 || fans[i - 1].first != fans[i - 2].first))
      ++r.non_manifold_vertices;
  a.component.resize(n);
  for (uint32_t t = 0; t < n; ++t) {
    a.component[t] = faces.find(t);
    if (a.component[t] == t) ++r.components;
  }
  r.closed = n > 0 && r.border_edges == 0;
  r.manifold = r.non_manifold_edges == 0 && r.non_manifold_vertices == 0;
}

// a halfedge mesh for CGAL's orientation and inside tests; only closed, manifold, consistent soups
void build_surface_mesh(Analysed& a) {
  const LayerValidation& r = a.report;
  if (!r.closed || !r.manifold || r.inconsistent_edges != 0) return;
  auto mesh = std::make_unique<SurfaceMesh>();
  mesh->reserve(a.soup.points.size(), a.soup.tris.size() * 3 / 2, a.soup.tris.size());
  for (const Point& p : a.soup.points) mesh->add_vertex(p);
  for (const Tri& t : a.soup.tris) {
    const SurfaceMesh::Face_index f = mesh->add_face(SurfaceMesh::Vertex_index(t[0]), SurfaceMesh::Vertex_index(t[1]),
                                                     SurfaceMesh::Vertex_index(t[2]));
    if (f == SurfaceMesh::null_face()) return;  // a configuration the halfedge structure refuses
  }
  a.mesh = std::move(mesh);
}

void measure_orientation(Analysed& a) {
  LayerValidation& r = a.report;
  double volume = 0.0;
  for (const Tri& t : a.soup.tris) {
    const Point &p = a.soup.points[t[0]], &q = a.soup.points[t[1]], &s = a.soup.points[t[2]];
    volume += (p.x() * (q.y() * s.z() - q.z() * s.y()) - p.y() * (q.x() * s.z() - q.z() * s.x()) +
               p.z() * (q.x() * s.y() - q.y() * s.x())) /
              6.0;
  }
  if (r.closed) r.volume = volume;
  if (!a.mesh) return;
  r.orientation =
      CGAL::Polygon_mesh_processing::is_outward_oriented(*a.mesh) ? Orientation::outward : Orientation::inward;
}

std::vector<Box> make_boxes(const Soup& soup) {
  std::vector<Box> boxes;
  boxes.reserve(soup.tris.size());
  for (uint32_t t = 0; t < soup.tris.size(); ++t) {
    const Tri& tri = soup.tris[t];
    boxes.emplace_back(soup.points[tri[0]].bbox() + soup.points[tri[1]].bbox() + soup.points[tri[2]].bbox(), t);
  }
  return boxes;
}

std::vector<const Box*> box_pointers(const std::vector<Box>& boxes) {
  std::vector<const Box*> out;
  out.reserve(boxes.size());
  for (const Box& b : boxes) out.push_back(&b);
  return out;
}

// counts calls and found pairs; throws StopCount at the bound, the deadline or a cancel
class Budget {
 public:
  Budget(const ValidateOptions& options, Progress* progress)
      : max_pairs_(options.max_pairs),
        deadline_(Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                     std::chrono::duration<double>(options.time_budget_seconds))),
        progress_(progress) {}
  void tick() {
    if ((++calls_ & 1023u) != 0) return;
    if (Progress::cancelled(progress_)) {
      cancelled_ = true;
      throw StopCount{};
    }
    if (Clock::now() > deadline_) {
      complete_ = false;
      throw StopCount{};
    }
  }
  void found() {
    if (++pairs_ >= max_pairs_) {
      complete_ = false;
      throw StopCount{};
    }
  }
  std::size_t pairs() const { return pairs_; }
  bool complete() const { return complete_; }
  bool cancelled() const { return cancelled_; }

 private:
  std::size_t max_pairs_;
  Clock::time_point deadline_;
  Progress* progress_;
  std::size_t calls_ = 0, pairs_ = 0;
  bool complete_ = true, cancelled_ = false;
};

// PMP::self_intersections' rule (do_faces_intersect): triangles sharing an edge intersect only
// when coplanar and overlapping; sharing a vertex, when an opposite edge meets the other triangle
bool soup_faces_intersect(const Soup& soup, const Tri& h, const Tri& g) {
  const auto& P = soup.points;
  int shared = 0, hi = -1, gj = -1;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (h[i] == g[j]) {
        ++shared;
        hi = i;
        gj = j;
      }
  if (shared == 3) return true;  // the same triangle twice
  if (shared == 2) {
    // the third vertex of each
    int r = 0, s = 0;
    for (int i = 0; i < 3; ++i)
      if (h[i] != g[0] && h[i] != g[1] && h[i] != g[2]) r = i;
    for (int j = 0; j < 3; ++j)
      if (g[j] != h[0] && g[j] != h[1] && g[j] != h[2]) s = j;
    const Point &p = P[h[(r + 1) % 3]], &q = P[h[(r + 2) % 3]], &pr = P[h[r]], &ps = P[g[s]];
    return CGAL::coplanar(p, q, pr, ps) && CGAL::coplanar_orientation(p, q, pr, ps) == CGAL::POSITIVE;
  }
  const Triangle th(P[h[0]], P[h[1]], P[h[2]]), tg(P[g[0]], P[g[1]], P[g[2]]);
  if (shared == 1) {
    const Segment sh(P[h[(hi + 1) % 3]], P[h[(hi + 2) % 3]]), sg(P[g[(gj + 1) % 3]], P[g[(gj + 2) % 3]]);
    return CGAL::do_intersect(th, sg) || CGAL::do_intersect(tg, sh);
  }
  return CGAL::do_intersect(th, tg);
}

Status count_self_intersections(const Soup& soup, const ValidateOptions& options, LayerValidation& r,
                                Progress* progress) {
  const std::vector<Box> boxes = make_boxes(soup);
  std::vector<const Box*> ptrs = box_pointers(boxes);
  Budget budget(options, progress);
  auto callback = [&](const Box* b, const Box* c) {
    budget.tick();
    if (soup_faces_intersect(soup, soup.tris[b->info()], soup.tris[c->info()])) budget.found();
  };
  try {
    CGAL::box_self_intersection_d<CGAL::Sequential_tag>(ptrs.begin(), ptrs.end(), callback, box_cutoff);
  } catch (const StopCount&) {
  }
  if (budget.cancelled()) return Status::cancelled();
  r.self_intersections = budget.pairs();
  r.self_intersections_complete = budget.complete();
  return {};
}

Status count_pair_intersections(const Soup& outer, const Soup& inner, const ValidateOptions& options,
                                PairValidation& pair, Progress* progress) {
  const std::vector<Box> a = make_boxes(outer), b = make_boxes(inner);
  std::vector<const Box*> pa = box_pointers(a), pb = box_pointers(b);
  Budget budget(options, progress);
  auto callback = [&](const Box* x, const Box* y) {
    budget.tick();
    const Tri& s = outer.tris[x->info()];
    const Tri& t = inner.tris[y->info()];
    const Triangle ts(outer.points[s[0]], outer.points[s[1]], outer.points[s[2]]);
    const Triangle tt(inner.points[t[0]], inner.points[t[1]], inner.points[t[2]]);
    if (CGAL::do_intersect(ts, tt)) budget.found();
  };
  try {
    CGAL::box_intersection_d<CGAL::Sequential_tag>(pa.begin(), pa.end(), pb.begin(), pb.end(), callback, box_cutoff);
  } catch (const StopCount&) {
  }
  if (budget.cancelled()) return Status::cancelled();
  pair.intersections = budget.pairs();
  pair.intersections_complete = budget.complete();
  return {};
}

using Side = CGAL::Side_of_triangle_mesh<SurfaceMesh, Kernel>;
using FaceTree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, CGAL::AABB_face_graph_triangle_primitive<SurfaceMesh>>>;

// CGAL's inside test (Side_of_triangle_mesh: the parity of a vertical ray's crossings, exact
// predicates) for a few points, without its AABB tree over the whole mesh (building that was most
// of the inside test's time, for one point per piece): the vertical ray from a point can only meet
// faces whose box holds the point's x and y, so a tree of those faces alone sees the same
// crossings. Where that ray is degenerate (through an edge or a vertex), CGAL's own test over the
// whole mesh (random rays) answers. Many points: CGAL's own test for all of them.
class InsideTest {
 public:
  InsideTest(const SurfaceMesh& mesh, std::size_t points) : mesh_(mesh) {
    if (points > few_points) return;
    face_boxes_.reserve(mesh.number_of_faces());
    for (SurfaceMesh::Face_index f : mesh.faces()) {
      CGAL::Bbox_3 box;
      for (SurfaceMesh::Vertex_index v : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) box += mesh.point(v).bbox();
      face_boxes_.push_back(box);
      box_ += box;
    }
  }
  CGAL::Bounded_side operator()(const Point& p) {
    if (face_boxes_.empty()) return full()(p);
    if (p.x() < box_.xmin() || p.x() > box_.xmax() || p.y() < box_.ymin() || p.y() > box_.ymax() ||
        p.z() < box_.zmin() || p.z() > box_.zmax())
      return CGAL::ON_UNBOUNDED_SIDE;
    std::vector<SurfaceMesh::Face_index> faces;
    for (std::size_t f = 0; f < face_boxes_.size(); ++f) {
      const CGAL::Bbox_3& b = face_boxes_[f];
      if (p.x() >= b.xmin() && p.x() <= b.xmax() && p.y() >= b.ymin() && p.y() <= b.ymax())
        faces.push_back(SurfaceMesh::Face_index(SurfaceMesh::size_type(f)));
    }
    if (faces.empty()) return CGAL::ON_UNBOUNDED_SIDE;  // the vertical ray meets no face
    FaceTree tree(faces.begin(), faces.end(), mesh_);
    tree.build();
    // CGAL's vertical ray, towards the nearer end of the mesh's box (Point_inside_vertical_ray_cast)
    const Kernel::Ray_3 ray(p, Kernel::Vector_3(0, 0, 2 * p.z() < box_.zmax() + box_.zmin() ? -1 : 1));
    std::pair<boost::logic::tribool, std::size_t> status(boost::logic::tribool(boost::logic::indeterminate), 0);
    CGAL::internal::Default_tree_helper<FaceTree> helper;
    CGAL::internal::Ray_3_Triangle_3_traversal_traits<FaceTree::AABB_traits, Kernel,
                                                      CGAL::internal::Default_tree_helper<FaceTree>, CGAL::Tag_true>
        traits(status, tree.traits(), helper);
    tree.traversal(ray, traits);
    if (boost::logic::indeterminate(status.first)) return full()(p);
    if (!status.first) return CGAL::ON_BOUNDARY;
    return (status.second & 1) == 1 ? CGAL::ON_BOUNDED_SIDE : CGAL::ON_UNBOUNDED_SIDE;
  }

 private:
  static constexpr std::size_t few_points = 64;
  Side& full() {
    if (!full_) full_ = std::make_unique<Side>(mesh_);
    return *full_;
  }
  const SurfaceMesh& mesh_;
  std::vector<CGAL::Bbox_3> face_boxes_;  // per face index; empty: CGAL's own test for every point
  CGAL::Bbox_3 box_;                      // of the faces
  std::unique_ptr<Side> full_;
};

// one vertex per connected piece of `inner`: without intersections a piece is entirely on one
// side. How many pieces lie outside `outer` (0 when `outer` has no closed surface to test against).
std::size_t pieces_outside(const Analysed& outer, const Analysed& inner) {
  if (!outer.mesh || inner.soup.tris.empty()) return 0;
  InsideTest side(*outer.mesh, inner.report.components);
  std::size_t outside = 0;
  for (uint32_t t = 0; t < inner.soup.tris.size(); ++t) {
    if (inner.component[t] != t) continue;  // the first triangle of each piece is its root
    if (side(inner.soup.points[inner.soup.tris[t][0]]) != CGAL::ON_BOUNDED_SIDE) ++outside;
  }
  return outside;
}

// the pair's nesting from its intersections and the pieces outside
void decide_nesting(const Analysed& outer, const Analysed& inner, std::size_t outside, PairValidation& pair) {
  if (!outer.mesh || inner.soup.tris.empty()) return;
  pair.components_outside = outside;
  if (pair.intersections > 0 || outside > 0)
    pair.nesting = Nesting::not_inside;
  else if (pair.intersections_complete)
    pair.nesting = Nesting::inside;
}

// the first step of a layer's analysis: checks the mesh and welds it into a soup (all the
// intersection counts need)
Status weld_layer(const MeshView& view, const std::string& what, Analysed& a) {
  STRATA_TRY(view.validate(what));
  if (view.vertex_count > UINT32_MAX || view.triangle_count > UINT32_MAX / 3)
    return Status::invalid(what + ": more than 1.4 billion triangles is beyond what validation handles");
  a.soup = weld(view);
  a.report = LayerValidation{};
  a.report.vertex_count = a.soup.points.size();
  a.report.triangle_count = view.triangle_count;
  a.report.degenerate_triangles = a.soup.degenerate;
  return {};
}

// the rest: topology, the halfedge mesh, orientation, the bounding volume
void finish_analysis(Analysed& a) {
  analyse_topology(a);
  build_surface_mesh(a);
  measure_orientation(a);
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  for (std::size_t i = 0; i < a.soup.points.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const double v = a.soup.points[i][k];
      lo[k] = i == 0 ? v : std::min(lo[k], v);
      hi[k] = i == 0 ? v : std::max(hi[k], v);
    }
  a.bbox_volume = (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
}

Status analyse(const MeshView& view, const std::string& what, Analysed& a) {
  STRATA_TRY(weld_layer(view, what, a));
  finish_analysis(a);
  return {};
}

std::string layer_name(std::size_t i) {
  return "layer " + std::to_string(i);
}

}  // namespace

bool ValidationReport::ok() const {
  for (const LayerValidation& layer : layers)
    if (!layer.ok()) return false;
  for (const PairValidation& pair : pairs)
    if (pair.nesting != Nesting::inside) return false;
  return true;
}

Status validate_layer(const MeshView& mesh, const ValidateOptions& options, LayerValidation& out, Progress* progress) {
  Analysed a;
  STRATA_TRY(analyse(mesh, "mesh", a));
  STRATA_TRY(count_self_intersections(a.soup, options, a.report, progress));
  out = a.report;
  Progress::step(progress, 1.0);
  return {};
}

Status validate_layers(const MeshView* layers, std::size_t count, const ValidateOptions& options, ValidationReport& out,
                       Progress* progress) {
  if (count > 0 && !layers) return Status::invalid("layers: no meshes given");
  out = ValidationReport{};
  // progress in units of triangles: analysis + self test per layer, then the pair tests
  double total = 0.0;
  for (std::size_t i = 0; i < count; ++i) total += 2.0 * double(layers[i].triangle_count) + 1.0;
  for (std::size_t i = 0; i + 1 < count; ++i)
    total += double(layers[i].triangle_count + layers[i + 1].triangle_count) + 1.0;
  std::mutex progress_mutex;
  double done = 0.0;
  auto advance = [&](double units) {
    std::lock_guard<std::mutex> lock(progress_mutex);
    done += units;
    return Progress::step(progress, total > 0 ? done / total : 1.0);
  };
  std::vector<Analysed> analysed(count);
  // in three steps, each a parallel loop of independent tasks, so that three layers on two cores
  // do not leave one core idle while the last layer is done: each layer's weld (what the
  // intersection counts need); then each layer's topology, halfedge mesh and orientation, each
  // pair's intersections and each layer's self-intersections, longest first; then each pair's
  // inside test (it needs the outer layer's halfedge mesh and the inner one's pieces)
  STRATA_TRY(parallel_for("validating the layers", count, int(options.threads), [&](std::size_t i, int) -> Status {
    return weld_layer(layers[i], layer_name(i), analysed[i]);
  }));
  const std::size_t pair_count = count > 0 ? count - 1 : 0;
  out.pairs.resize(pair_count);
  for (std::size_t i = 0; i < pair_count; ++i) {
    out.pairs[i].outer = i;
    out.pairs[i].inner = i + 1;
  }
  STRATA_TRY(parallel_for("validating the layers", pair_count + 2 * count, int(options.threads),
                          [&](std::size_t task, int) -> Status {
    if (task < pair_count) {
      const std::size_t i = task;
      STRATA_TRY(count_pair_intersections(analysed[i].soup, analysed[i + 1].soup, options, out.pairs[i], progress));
      if (!advance(double(layers[i].triangle_count + layers[i + 1].triangle_count) + 1.0)) return Status::cancelled();
    } else if (task < pair_count + count) {
      const std::size_t i = task - pair_count;
      // counts into a LayerValidation of its own: the topology task fills the report meanwhile
      LayerValidation counts;
      STRATA_TRY(count_self_intersections(analysed[i].soup, options, counts, progress));
      analysed[i].self_intersections = counts.self_intersections;
      analysed[i].self_intersections_complete = counts.self_intersections_complete;
      if (!advance(double(layers[i].triangle_count) + 0.5)) return Status::cancelled();
    } else {
      const std::size_t i = task - pair_count - count;
      finish_analysis(analysed[i]);
      if (!advance(double(layers[i].triangle_count) + 0.5)) return Status::cancelled();
    }
    return {};
  }));
  std::vector<std::size_t> outside(pair_count, 0);
  STRATA_TRY(parallel_for("validating the pairs of layers", pair_count, int(options.threads),
                          [&](std::size_t i, int) -> Status {
    outside[i] = pieces_outside(analysed[i], analysed[i + 1]);
    return {};
  }));
  for (Analysed& a : analysed) {
    a.report.self_intersections = a.self_intersections;
    a.report.self_intersections_complete = a.self_intersections_complete;
  }
  for (const Analysed& a : analysed) out.layers.push_back(a.report);
  for (std::size_t i = 0; i < pair_count; ++i) decide_nesting(analysed[i], analysed[i + 1], outside[i], out.pairs[i]);
  Progress::step(progress, 1.0);
  return {};
}

Status nesting_order(const MeshView* meshes, std::size_t count, std::vector<std::size_t>& order_out,
                     std::vector<std::size_t>& open_out, Progress* progress) {
  if (count > 0 && !meshes) return Status::invalid("meshes: none given");
  order_out.clear();
  open_out.clear();
  std::vector<Analysed> analysed(count);
  // each mesh's weld, then its halfedge mesh, on the worker pool (a layer of 4 M triangles takes
  // seconds for each); the first half of the progress
  STRATA_TRY(parallel_for("ordering the layers", count, 0, [&](std::size_t i, int) -> Status {
    return weld_layer(meshes[i], "mesh " + std::to_string(i), analysed[i]);
  }, progress, 0.0, 0.25));
  STRATA_TRY(parallel_for("ordering the layers", count, 0, [&](std::size_t i, int) -> Status {
    finish_analysis(analysed[i]);
    return {};
  }, progress, 0.25, 0.5));
  for (std::size_t i = 0; i < count; ++i)
    if (!analysed[i].mesh) open_out.push_back(i);
  constexpr std::size_t samples = 7;
  std::vector<std::unique_ptr<InsideTest>> sides(count);
  for (std::size_t i = 0; i < count; ++i)
    if (analysed[i].mesh) sides[i] = std::make_unique<InsideTest>(*analysed[i].mesh, samples * count);
  std::vector<std::size_t> depth(count, 0);
  for (std::size_t b = 0; b < count; ++b) {
    const std::vector<Point>& points = analysed[b].soup.points;
    if (points.empty()) continue;
    for (std::size_t a = 0; a < count; ++a) {
      if (a == b || !sides[a]) continue;
      // a few vertices spread over the mesh, by majority: robust to a slight touch or crossing
      const std::size_t n = std::min(samples, points.size());
      std::size_t inside = 0;
      for (std::size_t s = 0; s < n; ++s)
        if ((*sides[a])(points[s * points.size() / n]) == CGAL::ON_BOUNDED_SIDE) ++inside;
      if (2 * inside > n) ++depth[b];
    }
    if (!Progress::step(progress, 0.5 + 0.5 * double(b + 1) / double(count))) return Status::cancelled();
  }
  order_out.resize(count);
  std::iota(order_out.begin(), order_out.end(), std::size_t(0));
  std::stable_sort(order_out.begin(), order_out.end(), [&](std::size_t x, std::size_t y) {
    if (depth[x] != depth[y]) return depth[x] < depth[y];
    return analysed[x].bbox_volume > analysed[y].bbox_volume;
  });
  return {};
}

}  // namespace strata

// The two queries on the surface's CGAL AABB tree: closest point and first ray hit. Both run the
// tree's own prioritised traversal (nearer boxes first) with traits that prune by the best answer
// so far, and test triangles with the classic closed-form routines instead of CGAL's generic
// constructions (which build variant results and were most of the time in a profile).
#include <cmath>
#include <limits>
#include <utility>

#include "measure_internal.hpp"

namespace strata::measure {
namespace {

struct V {
  double x, y, z;
};
inline V v(const Point& p) { return {p.x(), p.y(), p.z()}; }
inline V operator-(V a, V b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline V operator+(V a, V b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V operator*(double s, V a) { return {s * a.x, s * a.y, s * a.z}; }
inline double dot(V a, V b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline V cross(V a, V b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }

// Ericson's closest point on triangle abc to p, with the Voronoi region it lies in
std::pair<V, Feature> closest_on_triangle(V p, V a, V b, V c) {
  const V ab = b - a, ac = c - a, ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return {a, Feature::vertex0};
  const V bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return {b, Feature::vertex1};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return {a + (d1 / (d1 - d3)) * ab, Feature::edge01};
  const V cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return {c, Feature::vertex2};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return {a + (d2 / (d2 - d6)) * ac, Feature::edge20};
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return {b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b), Feature::edge12};
  const double denominator = 1.0 / (va + vb + vc);
  return {a + (vb * denominator) * ab + (vc * denominator) * ac, Feature::face};
}

double squared_distance_to_box(V p, const CGAL::Bbox_3& box) {
  auto axis = [](double x, double lo, double hi) { return x < lo ? lo - x : (x > hi ? x - hi : 0.0); };
  const double dx = axis(p.x, box.xmin(), box.xmax()), dy = axis(p.y, box.ymin(), box.ymax()),
               dz = axis(p.z, box.zmin(), box.zmax());
  return dx * dx + dy * dy + dz * dz;
}

class ClosestTraits {
public:
  using Priority = double;  // higher first: the negated squared distance to the box
  ClosestTraits(const Surface& surface, V query, ClosestPoint best) : surface_(surface), query_(query), best_(best) {}
  bool go_further() const { return true; }
  void intersection(const Point&, const Primitive& primitive) {
    const std::size_t t = static_cast<std::size_t>(primitive.id() - surface_.triangles.cbegin());
    const Triangle& tri = surface_.triangles[t];
    const auto [point, feature] = closest_on_triangle(query_, v(tri[0]), v(tri[1]), v(tri[2]));
    const V offset = query_ - point;
    const double d = dot(offset, offset);
    if (d < best_.squared_distance) best_ = {Point(point.x, point.y, point.z), t, feature, d};
  }
  template <class Node>
  bool do_intersect(const Point&, const Node& node) const {
    return squared_distance_to_box(query_, node.bbox()) < best_.squared_distance;
  }
  template <class Node>
  std::pair<bool, Priority> do_intersect_with_priority(const Point&, const Node& node) const {
    const double d = squared_distance_to_box(query_, node.bbox());
    return {d < best_.squared_distance, -d};
  }
  const ClosestPoint& best() const { return best_; }

private:
  const Surface& surface_;
  V query_;
  ClosestPoint best_;
};

class RayTraits {
public:
  using Priority = double;  // higher first: the negated distance at which the ray enters the box
  RayTraits(const Surface& surface, V origin, V direction)
      : surface_(surface), origin_(origin), direction_(direction),
        inverse_{1.0 / direction.x, 1.0 / direction.y, 1.0 / direction.z} {}
  bool go_further() const { return true; }
  void intersection(const Point&, const Primitive& primitive) {
    const Triangle& tri = *primitive.id();
    const V a = v(tri[0]), e1 = v(tri[1]) - a, e2 = v(tri[2]) - a;
    const V p = cross(direction_, e2);
    const double det = dot(e1, p);
    if (det == 0.0) return;  // parallel to the plane
    const double inverse = 1.0 / det;
    const V s = origin_ - a;
    const double u = dot(s, p) * inverse;
    if (u < 0.0 || u > 1.0) return;
    const V q = cross(s, e1);
    const double w = dot(direction_, q) * inverse;
    if (w < 0.0 || u + w > 1.0) return;
    const double t = dot(e2, q) * inverse;
    if (t >= 0.0 && t < best_) best_ = t;
  }
  template <class Node>
  bool do_intersect(const Point&, const Node& node) const {
    return entry(node.bbox()) < best_;
  }
  template <class Node>
  std::pair<bool, Priority> do_intersect_with_priority(const Point&, const Node& node) const {
    const double t = entry(node.bbox());
    return {t < best_, -t};
  }
  double best() const { return best_; }

private:
  // where the ray enters the box (slab test; +infinity when it misses it)
  double entry(const CGAL::Bbox_3& box) const {
    double lo = 0.0, hi = best_;
    const double o[3] = {origin_.x, origin_.y, origin_.z}, inv[3] = {inverse_.x, inverse_.y, inverse_.z};
    for (int k = 0; k < 3; ++k) {
      double t0 = (box.min(k) - o[k]) * inv[k], t1 = (box.max(k) - o[k]) * inv[k];
      if (t0 > t1) std::swap(t0, t1);
      if (std::isnan(t0) || std::isnan(t1)) continue;  // a zero direction component inside the slab
      lo = std::max(lo, t0);
      hi = std::min(hi, t1);
      if (lo > hi) return std::numeric_limits<double>::infinity();
    }
    return lo;
  }
  const Surface& surface_;
  V origin_, direction_, inverse_;
  double best_ = std::numeric_limits<double>::infinity();
};

}  // namespace

ClosestPoint closest_point(const Surface& surface, const Point& query, const ClosestPoint* hint) {
  // the starting bound, a point of the surface, so the answer is at most that far: the previous
  // vertex's answer where there is one (neighbouring vertices are close, so it is tight and costs
  // no search), else a corner of the first triangle; the traversal opens the nearest boxes first,
  // so even a loose start tightens within a few triangles
  ClosestPoint start = hint ? *hint : ClosestPoint{surface.triangles.front()[0], 0, Feature::vertex0, 0.0};
  const V offset = v(query) - v(start.point);
  start.squared_distance = dot(offset, offset) * (1.0 + 1e-12) + 1e-300;
  ClosestTraits traits(surface, v(query), start);
  surface.tree.traversal_with_priority(query, traits);
  ClosestPoint best = traits.best();
  if (best.squared_distance >= start.squared_distance) {
    // nothing nearer than the start: its own triangle and feature stand, at its distance
    best.squared_distance = dot(offset, offset);
  }
  return best;
}

double first_hit(const Surface& surface, const Point& origin, const Vector& direction) {
  RayTraits traits(surface, v(origin), {direction.x(), direction.y(), direction.z()});
  surface.tree.traversal_with_priority(origin, traits);
  return std::isinf(traits.best()) ? -1.0 : traits.best();
}

double side(const Surface& surface, const ClosestPoint& closest, const Point& query) {
  const std::size_t t = closest.triangle;
  Vector normal = surface.face_normal[t];
  switch (closest.feature) {
    case Feature::vertex0: normal = surface.corner_normal[t][0]; break;
    case Feature::vertex1: normal = surface.corner_normal[t][1]; break;
    case Feature::vertex2: normal = surface.corner_normal[t][2]; break;
    case Feature::edge01: normal = surface.edge_normal[t][0]; break;
    case Feature::edge12: normal = surface.edge_normal[t][1]; break;
    case Feature::edge20: normal = surface.edge_normal[t][2]; break;
    case Feature::face: break;
  }
  return (query - closest.point) * normal;
}

}  // namespace strata::measure

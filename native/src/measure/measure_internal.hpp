// Internals of native/src/measure/: the surface measured to (a CGAL AABB tree over its
// triangles, with the pseudo-normals that give a closest point its side), the measured mesh's
// vertex normals, and the worker loops both measures run on.
#pragma once

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "strata/measure.hpp"
#include "strata/workers.hpp"

namespace strata::measure {

// plain doubles: the tree's queries are constructions (points, distances), which exact
// predicates would not make more exact, only slower
using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Vector = Kernel::Vector_3;
using Triangle = Kernel::Triangle_3;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, std::vector<Triangle>::const_iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

// refuses a mesh without vertices or with a non-finite position, naming it
Status check_positions(const MeshView& mesh, const std::string& what);

// per vertex, the index of the first vertex at a bit-identical position (Blender splits
// vertices at seams and sharp edges of imported meshes; the surface is one across them)
std::vector<uint32_t> weld_vertices(const MeshView& mesh);

// angle-weighted vertex normals (not normalized; zero for a vertex of no triangle of non-zero
// area) summed over welded vertices, indexed by vertex
std::vector<Vector> vertex_normals(const MeshView& mesh, const std::vector<uint32_t>& weld);

// the surface measured to
struct Surface {
  std::vector<Triangle> triangles;  // non-degenerate triangles only, in the tree
  std::vector<std::size_t> kept;    // the mesh's triangle of each of them
  Tree tree;
  // with pseudo-normals (for a signed distance), per kept triangle: the unit face normal, the
  // three edge pseudo-normals (edge i runs from corner i to corner i + 1) and the three corners'
  // vertex pseudo-normals
  std::vector<Vector> face_normal;
  std::vector<std::array<Vector, 3>> edge_normal, corner_normal;
};

// A surface is made in three steps: collect_surface checks the mesh and keeps its triangles (cheap;
// it refuses a mesh without a triangle of non-zero area, naming it), then build_tree and, for a
// signed distance, build_pseudo_normals, independent of each other: a measure runs them as tasks
// side by side (run_tasks).
Status collect_surface(const MeshView& mesh, const std::string& what, Surface& out);
void build_tree(Surface& surface);
void build_pseudo_normals(const MeshView& mesh, Surface& surface);

// runs the tasks (each serial: a tree, pseudo-normals, a mesh's vertex normals) over the worker
// pool, in the order given (the longest first keeps the threads busy to the end)
Status run_tasks(const std::vector<std::function<void()>>& tasks, unsigned threads, Progress* progress);

// the feature of a triangle a closest point lies on
enum class Feature : uint8_t { face, vertex0, vertex1, vertex2, edge01, edge12, edge20 };

struct ClosestPoint {
  Point point;
  std::size_t triangle = 0;  // index into Surface::triangles
  Feature feature = Feature::face;
  double squared_distance = 0.0;
};

// the nearest point of the surface to `query`; `hint` (a point of the surface near the answer,
// e.g. the previous vertex's) bounds the search from the start. The tree's traversal visits the
// nearer child box first and prunes boxes beyond the best distance so far; the point-triangle
// distance is Ericson's (Real-Time Collision Detection, 5.1.5), which also names the feature.
ClosestPoint closest_point(const Surface& surface, const Point& query, const ClosestPoint* hint);

// the distance along the unit direction `direction` from `origin` to the first triangle it hits
// (t >= 0; Moeller-Trumbore), or a negative value when it hits none. A ray in a triangle's plane
// does not hit that triangle (its neighbours across the edges it runs into do).
double first_hit(const Surface& surface, const Point& origin, const Vector& direction);

// the side of `query` against its closest point: the pseudo-normal of the feature the point lies
// on (face, edge or vertex), dotted with the offset; negative inside
double side(const Surface& surface, const ClosestPoint& closest, const Point& query);

// runs body(pair, first, last) over the vertices [0, counts[pair]) of every pair in one loop of
// chunks on the worker pool (strata/workers.hpp: no exception leaves a worker, out of memory
// becomes "out of memory while measuring: <size> needed"); a cancel stops the chunks not yet
// started. Progress goes from `from` to 1.
template <class Body>
Status for_chunks(const std::vector<std::size_t>& counts, unsigned threads, Progress* progress, double from,
                  Body&& body) {
  // fixed, and each pair's chunks start at its vertex 0: values do not depend on the thread
  // count, nor on the other pairs of the call
  constexpr std::size_t chunk = 2048;
  std::vector<std::size_t> first_chunk(counts.size() + 1, 0);  // of each pair, in the one loop
  for (std::size_t p = 0; p < counts.size(); ++p) first_chunk[p + 1] = first_chunk[p] + (counts[p] + chunk - 1) / chunk;
  return parallel_for(
      "measuring", first_chunk.back(), static_cast<int>(threads),
      [&](std::size_t c, int) -> Status {
        const std::size_t p = std::upper_bound(first_chunk.begin(), first_chunk.end(), c) - first_chunk.begin() - 1;
        const std::size_t first = (c - first_chunk[p]) * chunk;
        body(p, first, std::min(counts[p], first + chunk));
        return {};
      },
      progress, from, 1.0);
}

}  // namespace strata::measure

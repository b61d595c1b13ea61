// Benchmark of layer validation (strata::validate_layers) on the sample "three material plates"
// artifact (native/include/strata/sample.hpp) at the paper's three levels of detail:
// 46,530 / 186,120 / 744,480 triangles in 3 layers.
//
// Peer, measured in the same run on the same meshes: CGAL's own Polygon_mesh_processing on a
// Surface_mesh doing the same work (is_outward_oriented, self_intersections per layer,
// do_intersect per consecutive pair, Side_of_triangle_mesh for one point per pair). Strata's
// version adds welding, border / non-manifold / orientation counts and works on any triangle soup.
// Strata runs once on one thread and once with one thread per core (layers and pairs in parallel).
// Times are medians of repeated runs in milliseconds.
//
//   bench_validate [--quick]      prints a Markdown table (as in BENCHMARKS.md)
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/intersection.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <thread>
#include <vector>

#include "strata/sample.hpp"
#include "strata/validate.hpp"

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;

struct Layer {
  std::vector<float> positions;
  std::vector<int32_t> tris;
  strata::MeshView view() const {
    strata::MeshView v;
    v.positions = positions.data();
    v.vertex_count = positions.size() / 3;
    v.tri_vertices = tris.data();
    v.triangle_count = tris.size() / 3;
    return v;
  }
};

// the plate as Blender's loop triangles would give it (quads split along their first diagonal)
Layer make_layer(int index, int detail) {
  strata::PolyMesh poly;
  const strata::Status status = strata::sample_plate_layer(index, detail, poly);
  if (!status.ok()) {
    std::fprintf(stderr, "sample_plate_layer: %s\n", status.message().c_str());
    std::exit(1);
  }
  Layer layer;
  layer.positions = poly.positions;
  std::size_t loop = 0;
  for (int32_t size : poly.face_sizes) {
    const int32_t* v = poly.loop_vertices.data() + loop;
    layer.tris.insert(layer.tris.end(), {v[0], v[1], v[2]});
    if (size == 4) layer.tris.insert(layer.tris.end(), {v[0], v[2], v[3]});
    loop += static_cast<std::size_t>(size);
  }
  return layer;
}

SurfaceMesh surface_mesh(const Layer& layer) {
  SurfaceMesh mesh;
  for (std::size_t i = 0; i < layer.positions.size(); i += 3)
    mesh.add_vertex(Kernel::Point_3(layer.positions[i], layer.positions[i + 1], layer.positions[i + 2]));
  for (std::size_t t = 0; t < layer.tris.size(); t += 3)
    mesh.add_face(CGAL::SM_Vertex_index(layer.tris[t]), CGAL::SM_Vertex_index(layer.tris[t + 1]),
                  CGAL::SM_Vertex_index(layer.tris[t + 2]));
  return mesh;
}

template <class F>
double median_ms(int runs, F&& f) {
  std::vector<double> times;
  for (int r = 0; r < runs; ++r) {
    const auto start = std::chrono::steady_clock::now();
    f();
    times.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  }
  std::sort(times.begin(), times.end());
  return times[times.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  std::printf(
      "| triangles (3 layers) | Strata, 1 thread (ms) | Strata, %u threads (ms) | CGAL PMP on Surface_mesh, 1 thread "
      "(ms) | Strata %u threads / CGAL | result |\n",
      std::max(1u, std::thread::hardware_concurrency()), std::max(1u, std::thread::hardware_concurrency()));
  std::printf("| ---: | ---: | ---: | ---: | ---: | --- |\n");
  for (int detail = 0; detail <= 2; ++detail) {
    std::vector<Layer> layers;
    std::size_t triangles = 0;
    for (int i = 0; i < 3; ++i) {
      layers.push_back(make_layer(i, detail));
      triangles += layers.back().tris.size() / 3;
    }
    std::vector<strata::MeshView> views;
    for (const Layer& l : layers) views.push_back(l.view());
    const int runs = quick ? 1 : (detail == 2 ? 3 : 5);

    strata::ValidationReport report;
    auto validate = [&](unsigned threads) {
      strata::ValidateOptions options;
      options.threads = threads;
      const strata::Status status = strata::validate_layers(views.data(), views.size(), options, report);
      if (!status.ok()) std::fprintf(stderr, "validate_layers: %s\n", status.message().c_str()), std::exit(1);
    };
    const double one_thread = median_ms(runs, [&] { validate(1); });
    const double ours = median_ms(runs, [&] { validate(0); });

    bool cgal_ok = true;
    const double peer = median_ms(runs, [&] {
      std::vector<SurfaceMesh> meshes;
      for (const Layer& l : layers) meshes.push_back(surface_mesh(l));
      for (const SurfaceMesh& m : meshes) {
        std::vector<std::pair<SurfaceMesh::Face_index, SurfaceMesh::Face_index>> pairs;
        CGAL::Polygon_mesh_processing::self_intersections(m, std::back_inserter(pairs));
        cgal_ok = cgal_ok && pairs.empty() && CGAL::Polygon_mesh_processing::is_outward_oriented(m);
      }
      for (std::size_t i = 0; i + 1 < meshes.size(); ++i) {
        cgal_ok = cgal_ok && !CGAL::Polygon_mesh_processing::do_intersect(meshes[i], meshes[i + 1]);
        CGAL::Side_of_triangle_mesh<SurfaceMesh, Kernel> side(meshes[i]);
        cgal_ok = cgal_ok && side(meshes[i + 1].point(*meshes[i + 1].vertices().begin())) == CGAL::ON_BOUNDED_SIDE;
      }
    });
    std::printf("| %zu | %.0f | %.0f | %.0f | %.2f | %s (CGAL: %s) |\n", triangles, one_thread, ours, peer, ours / peer,
                report.ok() ? "all layers valid and nested" : "findings", cgal_ok ? "valid" : "findings");
    std::fflush(stdout);
  }
  return 0;
}

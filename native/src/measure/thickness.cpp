// The thickness of a layer over the next inner one, per vertex: the distance to the inner
// surface's nearest point (CloudCompare's cloud-to-mesh distance) and along the inward vertex
// normal to its first hit (what a core drill through the layer at that point would measure).
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>

#include "measure_internal.hpp"

namespace strata {

using namespace measure;

Status measure_thickness(MeasurePair* pairs, std::size_t pair_count, const MeasureOptions& options,
                         Progress* progress) {
  // the checks first, in pair order, so the message names the first mesh at fault
  std::vector<std::unique_ptr<Surface>> surfaces;
  for (std::size_t p = 0; p < pair_count; ++p) {
    pairs[p].no_hit = 0;
    STRATA_TRY(check_positions(pairs[p].from, pairs[p].from_name));
    surfaces.push_back(std::make_unique<Surface>());
    STRATA_TRY(collect_surface(pairs[p].to, pairs[p].to_name, *surfaces.back()));
  }
  // the serial part of every pair side by side: the trees first (the longest), then the measured
  // meshes' vertex normals
  std::vector<std::vector<Vector>> normals(pair_count);
  std::vector<std::function<void()>> tasks;
  for (std::size_t p = 0; p < pair_count; ++p) tasks.push_back([&, p] { build_tree(*surfaces[p]); });
  for (std::size_t p = 0; p < pair_count; ++p)
    tasks.push_back([&, p] { normals[p] = vertex_normals(pairs[p].from, weld_vertices(pairs[p].from)); });
  STRATA_TRY(run_tasks(tasks, options.threads, progress));

  std::vector<std::size_t> counts;
  for (std::size_t p = 0; p < pair_count; ++p) counts.push_back(pairs[p].from.vertex_count);
  std::vector<std::atomic<std::size_t>> no_hit(pair_count);
  STRATA_TRY(for_chunks(counts, options.threads, progress, 0.1, [&](std::size_t p, std::size_t first, std::size_t last) {
    const MeshView& from = pairs[p].from;
    const Surface& surface = *surfaces[p];
    std::size_t misses = 0;
    ClosestPoint previous;
    for (std::size_t v = first; v < last; ++v) {
      const float* position = from.position(v);
      const Point query(position[0], position[1], position[2]);
      previous = closest_point(surface, query, v > first ? &previous : nullptr);
      pairs[p].values[v] = static_cast<float>(std::sqrt(previous.squared_distance));
      float along = std::numeric_limits<float>::quiet_NaN();
      const double length = std::sqrt(normals[p][v].squared_length());
      if (length > 0.0) {
        const double distance = first_hit(surface, query, -normals[p][v] / length);
        if (distance >= 0.0) along = static_cast<float>(distance);
      }
      if (std::isnan(along)) ++misses;
      pairs[p].along_normal[v] = along;
    }
    no_hit[p] += misses;
  }));
  for (std::size_t p = 0; p < pair_count; ++p) pairs[p].no_hit = no_hit[p];
  return {};
}

Status measure_thickness(const MeshView& from, const MeshView& to, float* closest, float* along_normal,
                         ThicknessResult& result, const MeasureOptions& options, Progress* progress) {
  result = {};
  MeasurePair pair{from, to, options.from_name, options.to_name, closest, along_normal};
  STRATA_TRY(measure_thickness(&pair, 1, options, progress));
  result.no_hit = pair.no_hit;
  return {};
}

}  // namespace strata

// The change of a surface between two epochs or surveys, per vertex: the signed distance to the
// reference surface, negative inside it (material lost since the reference).
#include <cmath>
#include <memory>

#include "measure_internal.hpp"

namespace strata {

using namespace measure;

Status measure_change(MeasurePair* pairs, std::size_t pair_count, const MeasureOptions& options,
                      Progress* progress) {
  // the checks first, in pair order, so the message names the first mesh at fault
  std::vector<std::unique_ptr<Surface>> surfaces;
  for (std::size_t p = 0; p < pair_count; ++p) {
    STRATA_TRY(check_positions(pairs[p].from, pairs[p].from_name));
    surfaces.push_back(std::make_unique<Surface>());
    STRATA_TRY(collect_surface(pairs[p].to, pairs[p].to_name, *surfaces.back()));
  }
  // the serial part side by side: each reference's tree and its pseudo-normals (independent of
  // each other), the trees first (the longest)
  std::vector<std::function<void()>> tasks;
  for (std::size_t p = 0; p < pair_count; ++p) tasks.push_back([&, p] { build_tree(*surfaces[p]); });
  for (std::size_t p = 0; p < pair_count; ++p)
    tasks.push_back([&, p] { build_pseudo_normals(pairs[p].to, *surfaces[p]); });
  STRATA_TRY(run_tasks(tasks, options.threads, progress));

  std::vector<std::size_t> counts;
  for (std::size_t p = 0; p < pair_count; ++p) counts.push_back(pairs[p].from.vertex_count);
  return for_chunks(counts, options.threads, progress, 0.1, [&](std::size_t p, std::size_t first, std::size_t last) {
    const MeshView& mesh = pairs[p].from;
    const Surface& surface = *surfaces[p];
    ClosestPoint previous;
    for (std::size_t v = first; v < last; ++v) {
      const float* position = mesh.position(v);
      const Point query(position[0], position[1], position[2]);
      previous = closest_point(surface, query, v > first ? &previous : nullptr);
      const double distance = std::sqrt(previous.squared_distance);
      pairs[p].values[v] = static_cast<float>(side(surface, previous, query) < 0.0 ? -distance : distance);
    }
  });
}

Status measure_change(const MeshView& mesh, const MeshView& reference, float* signed_distance,
                      const MeasureOptions& options, Progress* progress) {
  MeasurePair pair{mesh, reference, options.from_name, options.to_name, signed_distance};
  return measure_change(&pair, 1, options, progress);
}

}  // namespace strata

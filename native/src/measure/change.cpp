// The change of a surface between two epochs or surveys, per vertex: the signed distance to the
// reference surface, negative inside it (material lost since the reference).
#include <cmath>

#include "measure_internal.hpp"

namespace strata {

using namespace measure;

Status measure_change(const MeshView& mesh, const MeshView& reference, float* signed_distance,
                      const MeasureOptions& options, Progress* progress) {
  STRATA_TRY(check_positions(mesh, options.from_name));
  Surface surface;
  STRATA_TRY(build_surface(reference, options.to_name, true, surface));
  return for_chunks(mesh.vertex_count, options.threads, progress, [&](std::size_t first, std::size_t last) {
    ClosestPoint previous;
    for (std::size_t v = first; v < last; ++v) {
      const float* p = mesh.position(v);
      const Point query(p[0], p[1], p[2]);
      previous = closest_point(surface, query, v > first ? &previous : nullptr);
      const double distance = std::sqrt(previous.squared_distance);
      signed_distance[v] = static_cast<float>(side(surface, previous, query) < 0.0 ? -distance : distance);
    }
  });
}

}  // namespace strata

// The thickness of a layer over the next inner one, per vertex: the distance to the inner
// surface's nearest point (CloudCompare's cloud-to-mesh distance) and along the inward vertex
// normal to its first hit (what a core drill through the layer at that point would measure).
#include <atomic>
#include <cmath>
#include <limits>

#include "measure_internal.hpp"

namespace strata {

using namespace measure;

Status measure_thickness(const MeshView& from, const MeshView& to, float* closest, float* along_normal,
                         ThicknessResult& result, const MeasureOptions& options, Progress* progress) {
  result = {};
  STRATA_TRY(check_positions(from, options.from_name));
  Surface surface;
  STRATA_TRY(build_surface(to, options.to_name, false, surface));
  const std::vector<Vector> normals = vertex_normals(from, weld_vertices(from));
  std::atomic<std::size_t> no_hit{0};
  STRATA_TRY(for_chunks(from.vertex_count, options.threads, progress, [&](std::size_t first, std::size_t last) {
    std::size_t misses = 0;
    ClosestPoint previous;
    for (std::size_t v = first; v < last; ++v) {
      const float* p = from.position(v);
      const Point query(p[0], p[1], p[2]);
      previous = closest_point(surface, query, v > first ? &previous : nullptr);
      closest[v] = static_cast<float>(std::sqrt(previous.squared_distance));
      float along = std::numeric_limits<float>::quiet_NaN();
      const double length = std::sqrt(normals[v].squared_length());
      if (length > 0.0) {
        const double distance = first_hit(surface, query, -normals[v] / length);
        if (distance >= 0.0) along = static_cast<float>(distance);
      }
      if (std::isnan(along)) ++misses;
      along_normal[v] = along;
    }
    no_hit += misses;
  }));
  result.no_hit = no_hit;
  return {};
}

}  // namespace strata

// The MEASURE shading's colour map coordinates: each corner samples a small colour-map image at
// its vertex's value, so both renderers (the GPU view and the CPU one) colour the layers through
// the texture path they already share, interpolating the value across a triangle the same way.
#include <algorithm>
#include <cmath>

#include "strata/measure.hpp"

namespace strata {

void measure_map_uvs(const float* values, std::size_t vertex_count, const int32_t* loop_vertices,
                     std::size_t loop_count, float lo, float hi, int map_width, float* uv) {
  (void)vertex_count;
  const float scale = 1.0f / (hi - lo);
  // texel centres of the first and last colour: the ends of the range get exactly those colours
  const float first = 0.5f / float(map_width), span = float(map_width - 1) / float(map_width);
  for (std::size_t l = 0; l < loop_count; ++l) {
    const float value = values[loop_vertices[l]];
    if (std::isnan(value)) {
      uv[2 * l] = 0.5f;
      uv[2 * l + 1] = 0.75f;
    } else {
      uv[2 * l] = first + span * std::clamp((value - lo) * scale, 0.0f, 1.0f);
      uv[2 * l + 1] = 0.25f;
    }
  }
}

}  // namespace strata

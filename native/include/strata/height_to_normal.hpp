// Strata core: height map (e.g. micro-profilometry) -> tangent-space normal map.
#pragma once

#include <vector>

#include "strata/status.hpp"

namespace strata {

// `height`: width * height values in physical units (e.g. mm), bottom row first; the image
// spans texel_size_u * width by texel_size_v * height of the same units on the surface.
// Central differences (clamped at the borders) give dh/du, dh/dv; the tangent-space normal is
// normalize(-strength * dh/du, -strength * dh/dv, 1): +X along U (tangent), +Y along V
// (bitangent), as Blender's Normal Map node expects. Output: RGBA float, (n + 1) / 2, alpha 1.
Status height_to_normal(const float* height, int width, int height_px, double texel_size_u, double texel_size_v,
                        double strength, std::vector<float>& rgba_out);

// A height map as an image holds it: `rgba` width * height RGBA floats (bottom row first), the
// red channel a height of `height_scale` units per 1.0; the map spans size_u x size_v units on
// the surface. The same normal map as height_to_normal.
Status height_image_to_normal(const float* rgba, int width, int height_px, double size_u, double size_v,
                              double height_scale, double strength, std::vector<float>& rgba_out);

}  // namespace strata

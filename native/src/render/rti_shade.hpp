// RTI relighting of a fragment in the multi-layer renderer (not a public header).
//
// A layer with an RtiView (strata/render.hpp) gets, where its coefficient maps saw the RTI, the
// RTI's colour for the light and mode instead of the PBR result. Keep in sync with
// strata_rti_layer_color in shaders/strata_rti_lib.glsl (the GPU layer view).
#pragma once

#include <string>

#include "strata/render.hpp"
#include "strata/shading.hpp"

namespace strata {

// the relit colour of the fragment at `uv`, linear rgb (the RTI's display-referred values decoded
// from sRGB, so the renderer's sRGB output gives them back). Returns true when the RTI gave the
// colour (it replaces the PBR result; tint still applies), false to shade normally: no RTI,
// geometry shading, or a texel the RTI does not see. Only the uv matters: the RTI is lit in its
// own frame with the viewer at its +z, as RTI viewers do, so the fragment's world-space normal
// and view direction do not enter.
bool rti_shade_fragment(const RtiView& rti, ShadingMode mode, const float uv[2], shading::Vec3& linear_color_out);

// refuses an RtiView the renderer cannot read (bad sizes, plane count, terms, null planes,
// non-finite light or parameters, weights that are not the light's), naming `what` (the layer)
Status check_rti_view(const RtiView& rti, const std::string& what);

}  // namespace strata

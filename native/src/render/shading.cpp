// The layer view's shading model. Keep in sync with shaders/strata_shading_lib.glsl.
//
// Metallic-roughness PBR as in glTF 2.0 / Filament:
//   diffuse   Lambert, albedo (1 - metallic) * base_color
//   specular  GGX distribution (Walter et al. 2007), height-correlated Smith visibility
//             (Heitz 2014), Schlick Fresnel with F0 = mix(0.04, base_color, metallic)
//   lights    a headlight (directional, from the camera, irradiance headlight_intensity) and a
//             hemispherical ambient mix(ground_color, sky_color, 0.5 + 0.5 n.z), scaled by
//             occlusion, applied to the diffuse albedo and to F0
// The BRDF itself is inline in strata/shading.hpp (the renderer vectorises it over batches of
// fragments); this file holds the sRGB transfer functions. Everything is linear rgb; the caller
// decodes sRGB textures and encodes the result.
#include "strata/shading.hpp"

#include <algorithm>

namespace strata::shading {

float srgb_to_linear(float c) {
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

float linear_to_srgb(float c) {
  c = std::clamp(c, 0.0f, 1.0f);
  return c <= 0.0031308f ? c * 12.92f : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

}  // namespace strata::shading

// The layer view's shading model. Keep in sync with shaders/strata_shading_lib.glsl.
//
// Metallic-roughness PBR as in glTF 2.0 / Filament:
//   diffuse   Lambert, albedo (1 - metallic) * base_color
//   specular  GGX distribution (Walter et al. 2007), height-correlated Smith visibility
//             (Heitz 2014), Schlick Fresnel with F0 = mix(0.04, base_color, metallic)
//   lights    a headlight (directional, from the camera, irradiance headlight_intensity) and a
//             hemispherical ambient mix(ground_color, sky_color, 0.5 + 0.5 n.z), scaled by
//             occlusion, applied to the diffuse albedo and to F0
// Everything is linear rgb; the caller decodes sRGB textures and encodes the result.
#include "strata/shading.hpp"

#include <algorithm>

namespace strata::shading {
namespace {

float ggx_distribution(float n_dot_h, float alpha) {
  const float a2 = alpha * alpha;
  const float d = n_dot_h * n_dot_h * (a2 - 1.0f) + 1.0f;
  return a2 / (pi * d * d);
}

// V = G / (4 n.l n.v), height-correlated Smith for GGX
float smith_visibility(float n_dot_v, float n_dot_l, float alpha) {
  const float a2 = alpha * alpha;
  const float gv = n_dot_l * std::sqrt(n_dot_v * n_dot_v * (1.0f - a2) + a2);
  const float gl = n_dot_v * std::sqrt(n_dot_l * n_dot_l * (1.0f - a2) + a2);
  return 0.5f / (gv + gl);
}

Vec3 schlick_fresnel(Vec3 f0, float v_dot_h) {
  const float m = 1.0f - v_dot_h;
  const float m5 = m * m * m * m * m;
  return f0 + (Vec3{1, 1, 1} - f0) * m5;
}

}  // namespace

float srgb_to_linear(float c) {
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

float linear_to_srgb(float c) {
  c = std::clamp(c, 0.0f, 1.0f);
  return c <= 0.0031308f ? c * 12.92f : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

Vec3 perturb_normal(Vec3 normal, Vec3 tangent, float bitangent_sign, const float texel[3], float strength) {
  const Vec3 n = normalize(normal);
  // tangent made orthogonal to the normal; bitangent from the sign as Blender does
  const Vec3 t = normalize(tangent - n * dot(n, tangent));
  const Vec3 b = cross(n, t) * (bitangent_sign < 0 ? -1.0f : 1.0f);
  const Vec3 ts{texel[0] * 2.0f - 1.0f, texel[1] * 2.0f - 1.0f, texel[2] * 2.0f - 1.0f};
  const Vec3 mapped = normalize(t * ts.x + b * ts.y + n * ts.z);
  // Blender's Normal Map node: strength blends from the geometric to the mapped normal
  if (strength == 1.0f) return mapped;
  return normalize(mix(n, mapped, std::max(strength, 0.0f)));
}

Vec3 ambient_light(Vec3 normal) { return mix(ground_color, sky_color, 0.5f + 0.5f * normal.z); }

Vec3 shade(const Surface& s, Vec3 to_viewer) {
  const Vec3 n = s.normal;
  const Vec3 v = to_viewer;
  // headlight: l = v, so the half vector h = normalize(v + l) is v itself and v.h = 1
  const float n_dot_v = std::max(dot(n, v), 1e-4f);
  const float n_dot_l = std::max(dot(n, v), 0.0f);
  const float n_dot_h = n_dot_l;
  const float v_dot_h = 1.0f;
  const float metallic = std::clamp(s.metallic, 0.0f, 1.0f);
  const float rough = std::clamp(s.roughness, min_roughness, 1.0f);
  const float alpha = rough * rough;

  const Vec3 albedo = s.base_color * (1.0f - metallic);
  const Vec3 f0 = mix(Vec3{dielectric_f0, dielectric_f0, dielectric_f0}, s.base_color, metallic);
  const Vec3 fresnel = schlick_fresnel(f0, v_dot_h);
  const Vec3 specular = fresnel * (ggx_distribution(n_dot_h, alpha) * smith_visibility(n_dot_v, n_dot_l, alpha));
  const Vec3 diffuse = (Vec3{1, 1, 1} - fresnel) * albedo * (1.0f / pi);
  const Vec3 direct = (diffuse + specular) * (headlight_intensity * n_dot_l);
  const Vec3 ambient = ambient_light(n) * (albedo + f0) * std::clamp(s.occlusion, 0.0f, 1.0f);
  return direct + ambient;
}

Vec3 diffuse_lighting(Vec3 normal, Vec3 to_viewer, float occlusion) {
  const float n_dot_l = std::max(dot(normal, to_viewer), 0.0f);
  const float direct = headlight_intensity * n_dot_l / pi;
  return Vec3{direct, direct, direct} + ambient_light(normal) * std::clamp(occlusion, 0.0f, 1.0f);
}

}  // namespace strata::shading

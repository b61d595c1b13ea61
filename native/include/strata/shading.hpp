// Strata core: the one shading model of the layer view (CPU renderer and GPU viewport).
//
// Metallic-roughness PBR: Lambert diffuse + GGX / Smith (height-correlated) specular with
// Schlick Fresnel, lit by a headlight (a directional light from the viewer) plus a
// hemispherical ambient (sky above, ground below, world +Z up as in Blender). All inputs and
// the result are linear rgb; sRGB textures are decoded before, the output encoded after.
// Written once here (inline, so the renderer's batch loops vectorise it; the sRGB functions in
// native/src/render/shading.cpp) and once in shaders/strata_shading_lib.glsl:
// keep the two in sync. The constants and light setup are documented in docs/renderer.md.
#pragma once

#include <cmath>

namespace strata::shading {

struct Vec3 {
  float x = 0, y = 0, z = 0;
};
inline Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator*(Vec3 a, float s) { return {a.x * s, a.y * s, a.z * s}; }
inline Vec3 operator*(Vec3 a, Vec3 b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
inline float dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(Vec3 a, Vec3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
// Everything below is inline and branch-free on purpose: the renderer shades fragments in
// batches, and a loop over a batch calling these compiles to SIMD code (4 or 8 lanes).
// c ? a : b per component (a select of whole structs would go through memory and stop the
// vectoriser)
inline Vec3 select(bool c, Vec3 a, Vec3 b) { return {c ? a.x : b.x, c ? a.y : b.y, c ? a.z : b.z}; }
inline Vec3 normalize(Vec3 a) {
  const float len2 = dot(a, a);
  const bool finite = len2 > 1e-30f;
  return select(finite, a * (1.0f / std::sqrt(finite ? len2 : 1.0f)), Vec3{0, 0, 1});
}
inline Vec3 mix(Vec3 a, Vec3 b, float t) { return a * (1.0f - t) + b * t; }
// by value, unlike std::max / std::clamp (which return references: a select between addresses
// that keeps the compiler from vectorising a loop over these functions)
inline float max_of(float a, float b) { return a > b ? a : b; }
inline float clamp_to(float x, float lo, float hi) { return x < lo ? lo : (x > hi ? hi : x); }

// --- the light setup (named so the GLSL twin uses the same numbers)
constexpr float headlight_intensity = 2.5f;          // irradiance of the headlight, normal incidence
constexpr Vec3 sky_color{0.30f, 0.31f, 0.34f};       // ambient radiance from +Z
constexpr Vec3 ground_color{0.12f, 0.11f, 0.10f};    // ambient radiance from -Z
constexpr float dielectric_f0 = 0.04f;               // Fresnel at normal incidence, non-metals
constexpr float min_roughness = 0.045f;              // keeps GGX finite for roughness 0
constexpr float pi = 3.14159265358979f;

// one surface point, all vectors world space and normalized
struct Surface {
  Vec3 base_color{0.8f, 0.8f, 0.8f};  // linear
  float roughness = 0.5f;             // perceptual, 0..1 (alpha = roughness^2)
  float metallic = 0.0f;
  float occlusion = 1.0f;             // ambient occlusion, 1 = none
  Vec3 normal{0, 0, 1};               // shading normal (after the normal map)
};

// sRGB transfer functions (IEC 61966-2-1), per channel
float srgb_to_linear(float c);
float linear_to_srgb(float c);

// tangent-space normal map (Blender's convention): `texel` rgb in [0, 1] (linear data), tangent
// from the UV map (+U), bitangent = sign * cross(normal, tangent) (+V, green up); `strength`
// scales the xy tilt like Blender's Normal Map node. Vectors need not be orthonormal.
// (perturb_unit_normal: the same for a normal that is unit length already; map_unit_normal:
// its result at strength 1, for callers that know the strength is 1)
inline Vec3 map_unit_normal(Vec3 n, Vec3 tangent, float bitangent_sign, const float texel[3]) {
  // tangent made orthogonal to the normal; bitangent from the sign as Blender does
  const Vec3 t = normalize(tangent - n * dot(n, tangent));
  const Vec3 b = cross(n, t) * (bitangent_sign < 0 ? -1.0f : 1.0f);
  const Vec3 ts{texel[0] * 2.0f - 1.0f, texel[1] * 2.0f - 1.0f, texel[2] * 2.0f - 1.0f};
  return normalize(t * ts.x + b * ts.y + n * ts.z);
}
inline Vec3 perturb_unit_normal(Vec3 n, Vec3 tangent, float bitangent_sign, const float texel[3], float strength) {
  const Vec3 mapped = map_unit_normal(n, tangent, bitangent_sign, texel);
  // Blender's Normal Map node: strength blends from the geometric to the mapped normal
  const Vec3 blended = normalize(mix(n, mapped, max_of(strength, 0.0f)));
  return select(strength == 1.0f, mapped, blended);
}
inline Vec3 perturb_normal(Vec3 normal, Vec3 tangent, float bitangent_sign, const float texel[3], float strength) {
  return perturb_unit_normal(normalize(normal), tangent, bitangent_sign, texel, strength);
}

// ambient radiance arriving around `normal` (hemisphere light: sky at +Z, ground at -Z)
inline Vec3 ambient_light(Vec3 normal) { return mix(ground_color, sky_color, 0.5f + 0.5f * normal.z); }

// outgoing radiance (linear rgb) towards the viewer; `to_viewer` is the unit vector from the
// point to the camera, which is also the headlight's direction
inline Vec3 shade(const Surface& s, Vec3 to_viewer) {
  const Vec3 n = s.normal;
  // headlight: l = v, so the half vector h = normalize(v + l) is v itself and v.h = 1, which
  // makes Schlick's Fresnel F0 exactly
  const float n_dot_v = max_of(dot(n, to_viewer), 1e-4f);
  const float n_dot_l = max_of(dot(n, to_viewer), 0.0f);
  const float n_dot_h = n_dot_l;
  const float metallic = clamp_to(s.metallic, 0.0f, 1.0f);
  const float rough = clamp_to(s.roughness, min_roughness, 1.0f);
  const float alpha = rough * rough;
  const float a2 = alpha * alpha;
  // GGX distribution (Walter et al. 2007)
  const float d = n_dot_h * n_dot_h * (a2 - 1.0f) + 1.0f;
  const float distribution = a2 / (pi * d * d);
  // V = G / (4 n.l n.v), height-correlated Smith for GGX (Heitz 2014)
  const float gv = n_dot_l * std::sqrt(n_dot_v * n_dot_v * (1.0f - a2) + a2);
  const float gl = n_dot_v * std::sqrt(n_dot_l * n_dot_l * (1.0f - a2) + a2);
  const float visibility = 0.5f / (gv + gl);

  const Vec3 albedo = s.base_color * (1.0f - metallic);
  const Vec3 f0 = mix(Vec3{dielectric_f0, dielectric_f0, dielectric_f0}, s.base_color, metallic);
  const Vec3 fresnel = f0;  // Schlick at v.h = 1
  const Vec3 specular = fresnel * (distribution * visibility);
  const Vec3 diffuse = (Vec3{1, 1, 1} - fresnel) * albedo * (1.0f / pi);
  const Vec3 direct = (diffuse + specular) * (headlight_intensity * n_dot_l);
  const Vec3 ambient = ambient_light(n) * (albedo + f0) * clamp_to(s.occlusion, 0.0f, 1.0f);
  return direct + ambient;
}

// the lighting a white diffuse surface receives (tint mode: tint x lighting)
inline Vec3 diffuse_lighting(Vec3 normal, Vec3 to_viewer, float occlusion) {
  const float n_dot_l = max_of(dot(normal, to_viewer), 0.0f);
  const float direct = headlight_intensity * n_dot_l / pi;
  return Vec3{direct, direct, direct} + ambient_light(normal) * clamp_to(occlusion, 0.0f, 1.0f);
}

}  // namespace strata::shading

// Strata core: the one shading model of the layer view (CPU renderer and GPU viewport).
//
// Metallic-roughness PBR: Lambert diffuse + GGX / Smith (height-correlated) specular with
// Schlick Fresnel, lit by a headlight (a directional light from the viewer) plus a
// hemispherical ambient (sky above, ground below, world +Z up as in Blender). All inputs and
// the result are linear rgb; sRGB textures are decoded before, the output encoded after.
// Written once here (native/src/shading.cpp) and once in shaders/strata_shading_lib.glsl:
// keep the two in sync. The constants and light setup are documented in docs/renderer.md.
#pragma once

#include <cmath>
#if defined(__SSE__)
#include <xmmintrin.h>
#endif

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
// 1 / sqrt(x) for x > 0: the SSE estimate refined by one Newton step (relative error ~2e-7,
// far below what 8-bit output can show; GLSL's normalize is no more exact)
inline float inverse_sqrt(float x) {
#if defined(__SSE__)
  const float y = _mm_cvtss_f32(_mm_rsqrt_ss(_mm_set_ss(x)));
  return y * (1.5f - 0.5f * x * y * y);
#else
  return 1.0f / std::sqrt(x);
#endif
}
inline Vec3 normalize(Vec3 a) {
  const float len2 = dot(a, a);
  return len2 > 1e-30f ? a * inverse_sqrt(len2) : Vec3{0, 0, 1};
}
inline Vec3 mix(Vec3 a, Vec3 b, float t) { return a * (1.0f - t) + b * t; }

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
Vec3 perturb_normal(Vec3 normal, Vec3 tangent, float bitangent_sign, const float texel[3], float strength);

// ambient radiance arriving around `normal` (hemisphere light: sky at +Z, ground at -Z)
Vec3 ambient_light(Vec3 normal);

// outgoing radiance (linear rgb) towards the viewer; `to_viewer` is the unit vector from the
// point to the camera, which is also the headlight's direction
Vec3 shade(const Surface& surface, Vec3 to_viewer);

// the lighting a white diffuse surface receives (tint mode: tint x lighting)
Vec3 diffuse_lighting(Vec3 normal, Vec3 to_viewer, float occlusion);

}  // namespace strata::shading

/* Strata: the layer view's shading model, GLSL twin of native/include/strata/shading.hpp and
 * of the fragment shading in native/src/render/material.cpp. Keep in sync with shading.hpp: the
 * viewport and the CPU renderer are compared pixel by pixel (tests/viewport).
 *
 * Metallic-roughness PBR as in glTF 2.0 / Filament:
 *   diffuse   Lambert, albedo (1 - metallic) * base_color
 *   specular  GGX distribution (Walter et al. 2007), height-correlated Smith visibility
 *             (Heitz 2014), Schlick Fresnel with F0 = mix(0.04, base_color, metallic)
 *   lights    a headlight (directional, from the viewer, irradiance strata_headlight) and a
 *             hemispherical ambient mix(ground, sky, 0.5 + 0.5 n.z) (world +Z up), scaled by
 *             occlusion, applied to the diffuse albedo and to F0
 * Textures are read with strata_sample: bilinear on texel centres, repeat wrap, v = 0 on the
 * bottom row, exactly like sample() in native/src/render/material.cpp (no mipmaps, no hardware
 * filtering, so both renderers read the same values). Everything is linear rgb. */

/* Keep in sync with native/include/strata/shading.hpp (the light setup) */
#define strata_headlight 2.5
#define strata_sky vec3(0.30, 0.31, 0.34)
#define strata_ground vec3(0.12, 0.11, 0.10)
#define strata_dielectric_f0 0.04
#define strata_min_roughness 0.045
#define strata_pi 3.14159265358979

float strata_srgb_to_linear(float c)
{
  return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4);
}

float strata_linear_to_srgb(float c)
{
  c = clamp(c, 0.0, 1.0);
  return c <= 0.0031308 ? c * 12.92 : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
}

vec3 strata_linear_to_srgb3(vec3 c)
{
  return vec3(strata_linear_to_srgb(c.r), strata_linear_to_srgb(c.g), strata_linear_to_srgb(c.b));
}

vec3 strata_srgb_to_linear3(vec3 c)
{
  return vec3(strata_srgb_to_linear(c.r), strata_srgb_to_linear(c.g), strata_srgb_to_linear(c.b));
}

/* normalize that never divides by zero (same fallback as the C++ normalize) */
vec3 strata_normalize(vec3 a)
{
  float len = length(a);
  return len > 0.0 ? a / len : vec3(0.0, 0.0, 1.0);
}

int strata_wrap(int i, int n)
{
  int r = i % n;
  return r < 0 ? r + n : r;
}

/* bilinear, repeat wrap, texel centres at (i + 0.5) / size (native/src/render/material.cpp sample) */
vec4 strata_sample(sampler2D tx, vec2 uv)
{
  ivec2 size = textureSize(tx, 0);
  vec2 f = uv * vec2(size) - 0.5;
  vec2 fl = floor(f);
  vec2 a = f - fl;
  ivec2 i = ivec2(fl);
  int x0 = strata_wrap(i.x, size.x), x1 = strata_wrap(i.x + 1, size.x);
  int y0 = strata_wrap(i.y, size.y), y1 = strata_wrap(i.y + 1, size.y);
  vec4 p00 = texelFetch(tx, ivec2(x0, y0), 0), p10 = texelFetch(tx, ivec2(x1, y0), 0);
  vec4 p01 = texelFetch(tx, ivec2(x0, y1), 0), p11 = texelFetch(tx, ivec2(x1, y1), 0);
  vec4 bottom = p00 + a.x * (p10 - p00);
  vec4 top = p01 + a.x * (p11 - p01);
  return bottom + a.y * (top - bottom);
}

float strata_ggx_distribution(float n_dot_h, float alpha)
{
  float a2 = alpha * alpha;
  float d = n_dot_h * n_dot_h * (a2 - 1.0) + 1.0;
  return a2 / (strata_pi * d * d);
}

/* V = G / (4 n.l n.v), height-correlated Smith for GGX */
float strata_smith_visibility(float n_dot_v, float n_dot_l, float alpha)
{
  float a2 = alpha * alpha;
  float gv = n_dot_l * sqrt(n_dot_v * n_dot_v * (1.0 - a2) + a2);
  float gl = n_dot_v * sqrt(n_dot_l * n_dot_l * (1.0 - a2) + a2);
  return 0.5 / (gv + gl);
}

vec3 strata_schlick_fresnel(vec3 f0, float v_dot_h)
{
  float m = 1.0 - v_dot_h;
  float m5 = m * m * m * m * m;
  return f0 + (vec3(1.0) - f0) * m5;
}

/* tangent-space normal map, Blender's convention (green = +V); strength blends from the
 * geometric to the mapped normal like Blender's Normal Map node */
vec3 strata_perturb_normal(vec3 normal, vec3 tangent, float bitangent_sign, vec3 texel, float strength)
{
  vec3 n = strata_normalize(normal);
  vec3 t = strata_normalize(tangent - n * dot(n, tangent));
  vec3 b = cross(n, t) * (bitangent_sign < 0.0 ? -1.0 : 1.0);
  vec3 ts = texel * 2.0 - 1.0;
  vec3 mapped = strata_normalize(t * ts.x + b * ts.y + n * ts.z);
  return strata_normalize(mix(n, mapped, max(strength, 0.0)));
}

vec3 strata_ambient_light(vec3 normal)
{
  return mix(strata_ground, strata_sky, 0.5 + 0.5 * normal.z);
}

/* outgoing radiance towards the viewer; v is also the headlight's direction */
vec3 strata_shade(vec3 base_color, float roughness, float metallic, float occlusion, vec3 n, vec3 v)
{
  vec3 l = v;
  vec3 h = strata_normalize(v + l);
  float n_dot_v = max(dot(n, v), 1e-4);
  float n_dot_l = max(dot(n, l), 0.0);
  float n_dot_h = max(dot(n, h), 0.0);
  float v_dot_h = max(dot(v, h), 0.0);
  metallic = clamp(metallic, 0.0, 1.0);
  float rough = clamp(roughness, strata_min_roughness, 1.0);
  float alpha = rough * rough;

  vec3 albedo = base_color * (1.0 - metallic);
  vec3 f0 = mix(vec3(strata_dielectric_f0), base_color, metallic);
  vec3 fresnel = strata_schlick_fresnel(f0, v_dot_h);
  vec3 specular = fresnel * (strata_ggx_distribution(n_dot_h, alpha) *
                             strata_smith_visibility(n_dot_v, n_dot_l, alpha));
  vec3 diffuse = (vec3(1.0) - fresnel) * albedo * (1.0 / strata_pi);
  vec3 direct = (diffuse + specular) * (strata_headlight * n_dot_l);
  vec3 ambient = strata_ambient_light(n) * (albedo + f0) * clamp(occlusion, 0.0, 1.0);
  return direct + ambient;
}

/* the lighting a white diffuse surface receives (tint: tint x lighting) */
vec3 strata_diffuse_lighting(vec3 normal, vec3 to_viewer, float occlusion)
{
  float n_dot_l = max(dot(normal, to_viewer), 0.0);
  float direct = strata_headlight * n_dot_l / strata_pi;
  return vec3(direct) + strata_ambient_light(normal) * clamp(occlusion, 0.0, 1.0);
}

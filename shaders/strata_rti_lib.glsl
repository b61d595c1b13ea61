/* Strata: RTI relighting on the GPU, GLSL twin of native/src/rti/rti_eval.cpp.
 * Keep in sync with native/src/rti/rti_eval.cpp (basis, normals, viewing modes).
 *
 * An RTI stores per pixel the coefficients of a function of the light direction l (image frame:
 * +x right, +y up, +z towards the camera; l.z >= 0):
 *   PTM  L(lu, lv) = a0 lu^2 + a1 lv^2 + a2 lu lv + a3 lu + a4 lv + a5   (Malzbender et al. 2001)
 *   HSH  2nd (4 terms) / 3rd (9 terms) order hemispherical harmonics     (Gautron et al. 2004)
 * Colour: RGB (one function per channel), LRGB (luminance function x per-pixel colour), LUM.
 * Coefficients are in 0..1 intensity units (what strata::Rti holds after reading any format).
 *
 * Suggested texture layout (one texel per RTI pixel, float textures, v = 0 on the bottom row):
 *   RGB   one RGB texture per term t holding (red_t, green_t, blue_t)   -> coeff[t]
 *   LRGB  terms packed three per texture (a0 a1 a2), (a3 a4 a5), ...    -> lum[t]; colour texture
 * The modes that need the surface normal (specular enhancement, diffuse gain, false colour) take
 * it as an input: sample the normal map strata bakes (rti_normals_albedo / rti_bake) rather than
 * searching for it per fragment; strata_rti_ptm_normal is the closed form for PTMs when a shader
 * wants it anyway. */

#define STRATA_RTI_PI 3.14159265358979
#define STRATA_RTI_MODE_STANDARD 0
#define STRATA_RTI_MODE_SPECULAR 1
#define STRATA_RTI_MODE_DIFFUSE_GAIN 2
#define STRATA_RTI_MODE_NORMALS 3

/* normalised, below-horizon lights clamped to grazing, a zero vector becomes straight above */
vec3 strata_rti_light(vec3 l)
{
  l.z = max(l.z, 0.0);
  float len = length(l);
  return len > 1e-12 ? l / len : vec3(0.0, 0.0, 1.0);
}

void strata_rti_ptm_weights(vec3 l, out float w[9])
{
  l = strata_rti_light(l);
  w[0] = l.x * l.x;
  w[1] = l.y * l.y;
  w[2] = l.x * l.y;
  w[3] = l.x;
  w[4] = l.y;
  w[5] = 1.0;
  w[6] = 0.0;
  w[7] = 0.0;
  w[8] = 0.0;
}

void strata_rti_hsh_weights(vec3 l, int terms, out float w[9])
{
  l = strata_rti_light(l);
  float phi = atan(l.y, l.x);
  if (phi < 0.0) {
    phi += 2.0 * STRATA_RTI_PI;
  }
  float theta = min(acos(min(1.0, l.z)), STRATA_RTI_PI / 2.0 - 0.01);
  float ct = cos(theta), ct2 = ct * ct;
  float s = sqrt(max(0.0, ct - ct2));
  float cp = cos(phi), sp = sin(phi);
  w[0] = 1.0 / sqrt(2.0 * STRATA_RTI_PI);
  w[1] = sqrt(6.0 / STRATA_RTI_PI) * cp * s;
  w[2] = sqrt(3.0 / (2.0 * STRATA_RTI_PI)) * (2.0 * ct - 1.0);
  w[3] = sqrt(6.0 / STRATA_RTI_PI) * sp * s;
  w[4] = 0.0;
  w[5] = 0.0;
  w[6] = 0.0;
  w[7] = 0.0;
  w[8] = 0.0;
  if (terms > 4) {
    w[4] = sqrt(30.0 / STRATA_RTI_PI) * cos(2.0 * phi) * (ct2 - ct);
    w[5] = sqrt(30.0 / STRATA_RTI_PI) * cp * (2.0 * ct - 1.0) * s;
    w[6] = sqrt(5.0 / (2.0 * STRATA_RTI_PI)) * (1.0 - 6.0 * ct + 6.0 * ct2);
    w[7] = sqrt(30.0 / STRATA_RTI_PI) * sp * (2.0 * ct - 1.0) * s;
    w[8] = sqrt(30.0 / STRATA_RTI_PI) * sin(2.0 * phi) * (ct2 - ct);
  }
}

/* is_hsh: 0 for a PTM (terms = 6), 1 for HSH (terms 4 or 9) */
void strata_rti_weights(int is_hsh, int terms, vec3 l, out float w[9])
{
  if (is_hsh != 0) {
    strata_rti_hsh_weights(l, terms, w);
  }
  else {
    strata_rti_ptm_weights(l, w);
  }
}

/* RGB RTIs: coeff[t] = (red, green, blue) coefficient of term t */
vec3 strata_rti_eval_rgb(vec3 coeff[9], float w[9], int terms)
{
  vec3 c = vec3(0.0);
  for (int t = 0; t < 9; t++) {
    if (t < terms) {
      c += coeff[t] * w[t];
    }
  }
  return c;
}

/* LRGB / LUM RTIs: the luminance function times the pixel's colour (vec3(1.0) for LUM) */
vec3 strata_rti_eval_lrgb(float lum[9], vec3 color, float w[9], int terms)
{
  float l = 0.0;
  for (int t = 0; t < 9; t++) {
    if (t < terms) {
      l += lum[t] * w[t];
    }
  }
  return l * color;
}

float strata_rti_ptm_value(float a[6], float u, float v)
{
  return a[0] * u * u + a[1] * v * v + a[2] * u * v + a[3] * u + a[4] * v + a[5];
}

/* the PTM normal: the biquadratic's maximum; where it has none inside the unit disc, the
 * maximum on the unit circle (a grazing normal) */
vec3 strata_rti_ptm_normal(float a[6])
{
  float det = 4.0 * a[0] * a[1] - a[2] * a[2];
  if (det > 1e-12 && a[0] < 0.0) {
    float u = (a[2] * a[4] - 2.0 * a[1] * a[3]) / det;
    float v = (a[2] * a[3] - 2.0 * a[0] * a[4]) / det;
    float r2 = u * u + v * v;
    if (r2 <= 1.0) {
      return vec3(u, v, sqrt(1.0 - r2));
    }
  }
  int best = 0;
  float best_value = -1e30;
  for (int k = 0; k < 72; k++) {
    float phi = 2.0 * STRATA_RTI_PI * float(k) / 72.0;
    float value = strata_rti_ptm_value(a, cos(phi), sin(phi));
    if (value > best_value) {
      best_value = value;
      best = k;
    }
  }
  float lo = 2.0 * STRATA_RTI_PI * float(best - 1) / 72.0;
  float hi = 2.0 * STRATA_RTI_PI * float(best + 1) / 72.0;
  for (int it = 0; it < 40; it++) {
    float m1 = lo + (hi - lo) * 0.381966, m2 = lo + (hi - lo) * 0.618034;
    if (strata_rti_ptm_value(a, cos(m1), sin(m1)) < strata_rti_ptm_value(a, cos(m2), sin(m2))) {
      lo = m1;
    }
    else {
      hi = m2;
    }
  }
  float phi = 0.5 * (lo + hi);
  return vec3(cos(phi), sin(phi), 0.0);
}

/* kd * colour + ks * (n.h)^exponent, h between the light and the viewer (+z) */
vec3 strata_rti_specular(vec3 color, vec3 n, vec3 l, float kd, float ks, float exponent)
{
  vec3 h = normalize(strata_rti_light(l) + vec3(0.0, 0.0, 1.0));
  return kd * color + vec3(ks * pow(max(0.0, dot(n, h)), exponent));
}

/* C(n) + gain * (C(l) - C(n)): color_l lit from l, color_n lit from the normal's direction */
vec3 strata_rti_diffuse_gain(vec3 color_l, vec3 color_n, float gain)
{
  return color_n + gain * (color_l - color_n);
}

vec3 strata_rti_normal_color(vec3 n)
{
  return 0.5 * n + 0.5;
}

/* one mode for an RGB-style evaluation: color_l = colour for l, color_n = colour for n */
vec3 strata_rti_shade(int mode, vec3 color_l, vec3 color_n, vec3 n, vec3 l, float kd, float ks, float exponent,
                      float gain)
{
  vec3 c = color_l;
  if (mode == STRATA_RTI_MODE_SPECULAR) {
    c = strata_rti_specular(color_l, n, l, kd, ks, exponent);
  }
  else if (mode == STRATA_RTI_MODE_DIFFUSE_GAIN) {
    c = strata_rti_diffuse_gain(color_l, color_n, gain);
  }
  else if (mode == STRATA_RTI_MODE_NORMALS) {
    c = strata_rti_normal_color(n);
  }
  return clamp(c, 0.0, 1.0);
}

/* --- a layer's RTI in the layer view (twin of native/src/render/rti_shade.cpp, keep in sync)
 *
 * rti_bake(coefficients = true) resamples the RTI into the layer's UV space; the planes are the
 * slices of one RGBA32F array texture, value k of a texel in slice k / 3, channel k % 3:
 * [coefficients (RGB: red terms, green terms, blue terms; else the luminance terms)]
 * [LRGB: the colour] [the unit normal in the RTI frame, (0, 0, 0) where the RTI did not see it].
 * Read bilinearly on texel centres like strata_sample, but clamped to the edge (an RTI does not
 * tile). The light's basis
 * weights come precomputed from the CPU (the same code as the CPU renderer's). */

#define STRATA_RTI_MAX_FLOATS 30

vec4 strata_rti_plane(sampler2DArray tx, ivec2 size, vec2 uv, int plane)
{
  vec2 f = uv * vec2(size) - 0.5;
  vec2 fl = floor(f);
  vec2 a = f - fl;
  ivec2 i = ivec2(fl);
  int x0 = clamp(i.x, 0, size.x - 1), x1 = clamp(i.x + 1, 0, size.x - 1);
  int y0 = clamp(i.y, 0, size.y - 1), y1 = clamp(i.y + 1, 0, size.y - 1);
  vec4 p00 = texelFetch(tx, ivec3(x0, y0, plane), 0), p10 = texelFetch(tx, ivec3(x1, y0, plane), 0);
  vec4 p01 = texelFetch(tx, ivec3(x0, y1, plane), 0), p11 = texelFetch(tx, ivec3(x1, y1, plane), 0);
  vec4 bottom = p00 + a.x * (p10 - p00);
  vec4 top = p01 + a.x * (p11 - p01);
  return bottom + a.y * (top - bottom);
}

/* the RTI's colour of the fragment at uv, linear rgb (the RTI's display values decoded from
 * sRGB); false where the layer has no RTI or the RTI did not see the texel */
bool strata_rti_layer_color(sampler2DArray tx, vec2 uv, vec4 weights[3], vec4 light, vec4 params, vec4 info,
                            out vec3 linear_color)
{
  linear_color = vec3(0.0);
  int planes = int(info.w + 0.5);
  if (planes <= 0) {
    return false;
  }
  int is_hsh = int(info.x + 0.5), terms = int(info.y + 0.5), color_kind = int(info.z + 0.5);
  int stride = color_kind == 0 ? 3 * terms : terms;
  int floats = stride + (color_kind == 1 ? 3 : 0) + 3;
  float f[STRATA_RTI_MAX_FLOATS];
  ivec2 size = textureSize(tx, 0).xy;
  for (int p = 0; p < 10; p++) {
    if (p < planes) {
      vec4 v = strata_rti_plane(tx, size, uv, p);
      f[3 * p] = v.r;
      f[3 * p + 1] = v.g;
      f[3 * p + 2] = v.b;
    }
  }
  vec3 n = vec3(f[floats - 3], f[floats - 2], f[floats - 1]);
  float len2 = dot(n, n);
  if (!(len2 > 0.25)) {
    return false;
  }
  n *= inversesqrt(len2);
  float w[9];
  for (int t = 0; t < 9; t++) {
    w[t] = weights[t / 4][t % 4];
  }
  int mode = int(light.w + 0.5);
  float wn[9];
  strata_rti_weights(is_hsh, terms, n, wn);
  vec3 color_l, color_n;
  if (color_kind == 0) {
    vec3 coeff[9];
    for (int t = 0; t < 9; t++) {
      coeff[t] = t < terms ? vec3(f[t], f[terms + t], f[2 * terms + t]) : vec3(0.0);
    }
    color_l = strata_rti_eval_rgb(coeff, w, terms);
    color_n = strata_rti_eval_rgb(coeff, wn, terms);
  }
  else {
    float lum[9];
    for (int t = 0; t < 9; t++) {
      lum[t] = t < terms ? f[t] : 0.0;
    }
    vec3 tint = color_kind == 1 ? vec3(f[stride], f[stride + 1], f[stride + 2]) : vec3(1.0);
    color_l = strata_rti_eval_lrgb(lum, tint, w, terms);
    color_n = strata_rti_eval_lrgb(lum, tint, wn, terms);
  }
  vec3 c = strata_rti_shade(mode, color_l, color_n, n, light.xyz, params.x, params.y, params.z, params.w);
  linear_color = strata_srgb_to_linear3(c);
  return true;
}

/* Strata: RTI relighting on the GPU, GLSL twin of native/src/rti_eval.cpp.
 * Keep in sync with native/src/rti_eval.cpp (basis, normals, viewing modes).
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

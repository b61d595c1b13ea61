/* Strata layer view, resolve pass: the selection rule and the weights (ARCHITECTURE.md §4).
 *
 * Each slice i of layer_color_tx holds layer i's nearest fragment (strata_layer_frag.glsl):
 * a >= 0 (its depth) when front facing, so the layer is present with colour rgb; a = -2 when
 * back facing and -1 when empty, so the layer is absent. The composite is the weighted mean of the
 * present layers with the Rule's weights (layers.weights in the add-on: v_alpha / d for a
 * highlighted layer, (1 - v_alpha) / (k - d) for the others), renormalised so the weights
 * present sum to 1; where their sum is 0 the pixel is uncovered (0, 0, 0, 0). This is
 * resolve_pixel in native/src/render/resolve.cpp (keep in sync). The paper sorts per-pixel fragment
 * lists (k-buffer / A-buffer); the composite is order independent, so none are needed here.
 *
 * With a section on (strata_view.section_plane not 0, docs/section.md), a layer whose nearest
 * remaining fragment faces away contains the point P where the pixel's view ray meets the plane:
 * it is present with the cap's colour, the tint of the innermost such layer lit as a flat
 * surface at P (the plane's normal turned to the viewer). This is add_caps in
 * native/src/render/resolve.cpp (keep in sync).
 *
 * Outputs: out_color = sRGB encoded, straight alpha, exactly the CPU renderer's pixel;
 * out_depth = depth of the nearest layer that contributes, or of P (1 where uncovered), so the
 * composite is depth tested against the rest of the scene. */

void main()
{
  ivec2 texel = ivec2(screen_uv * vec2(textureSize(layer_color_tx, 0).xy));
  float weight_sum = 0.0;
  vec3 sum = vec3(0.0);
  float nearest = 1.0;
  int cap_layer = -1;
  float cap_weight = 0.0;
  for (int i = 0; i < layer_count; i++) {
    vec4 fragment = texelFetch(layer_color_tx, ivec3(texel, i), 0);
    float w = strata_weights.weights[i / 4][i % 4];
    if (fragment.a < 0.0) {
      if (fragment.a < -1.5 && w > 0.0) { /* back facing: the layer contains the cut */
        cap_layer = i;                     /* ascending: the last is the innermost */
        cap_weight += w;
      }
      continue; /* back facing or no fragment: absent */
    }
    weight_sum += w;
    if (w <= 0.0) {
      continue;
    }
    sum += fragment.rgb * w;
    nearest = min(nearest, fragment.a);
  }
  vec4 plane = strata_view.section_plane;
  if (cap_layer >= 0 && cap_weight > 0.0 && plane.xyz != vec3(0.0)) {
    vec2 ndc = screen_uv * 2.0 - 1.0;
    vec4 near_h = strata_section.world_from_clip * vec4(ndc, -1.0, 1.0);
    vec4 far_h = strata_section.world_from_clip * vec4(ndc, 1.0, 1.0);
    vec3 near_point = near_h.xyz / near_h.w, far_point = far_h.xyz / far_h.w;
    vec3 to_viewer = strata_normalize(near_point - far_point);
    vec3 normal = dot(plane.xyz, to_viewer) < 0.0 ? -plane.xyz : plane.xyz;
    vec3 color = strata_section.cap_tint[cap_layer].rgb * strata_diffuse_lighting(normal, to_viewer, 1.0);
    sum += color * cap_weight;
    weight_sum += cap_weight;
    /* the cap's depth: P on the ray */
    vec3 ray = far_point - near_point;
    float t = -(dot(plane.xyz, near_point) + plane.w) / dot(plane.xyz, ray);
    vec4 clip = strata_view.view_projection * vec4(near_point + clamp(t, 0.0, 1.0) * ray, 1.0);
    nearest = min(nearest, clamp(clip.z / clip.w * 0.5 + 0.5, 0.0, 1.0));
  }
  if (!(weight_sum > 0.0)) {
    out_color = vec4(0.0);
    out_depth = 1.0;
    return;
  }
  vec3 c = sum / weight_sum;
  /* a NaN texel must not become a NaN pixel (native write_pixel) */
  c = vec3(isnan(c.r) ? 0.0 : c.r, isnan(c.g) ? 0.0 : c.g, isnan(c.b) ? 0.0 : c.b);
  out_color = vec4(strata_linear_to_srgb3(c), 1.0);
  out_depth = nearest;
}

/* Strata layer view, resolve pass: the selection rule and the weights (ARCHITECTURE.md §4).
 *
 * Each slice i of layer_color_tx holds layer i's nearest fragment (strata_layer_frag.glsl):
 * a >= 0 (its depth) when front facing, so the layer is present with colour rgb; a < 0 when
 * back facing or empty, so the layer is absent. The composite is the weighted mean of the
 * present layers with the Rule's weights (layers.weights in the add-on: v_alpha / d for a
 * highlighted layer, (1 - v_alpha) / (k - d) for the others), renormalised so the weights
 * present sum to 1; where their sum is 0 the pixel is uncovered (0, 0, 0, 0). This is
 * resolve_pixel in native/src/render/resolve.cpp (keep in sync). The paper sorts per-pixel fragment
 * lists (k-buffer / A-buffer); the composite is order independent, so none are needed here.
 *
 * Outputs: out_color = sRGB encoded, straight alpha, exactly the CPU renderer's pixel;
 * out_depth = depth of the nearest layer that contributes (1 where uncovered), so the
 * composite is depth tested against the rest of the scene. */

void main()
{
  ivec2 texel = ivec2(screen_uv * vec2(textureSize(layer_color_tx, 0).xy));
  float weight_sum = 0.0;
  vec3 sum = vec3(0.0);
  float nearest = 1.0;
  for (int i = 0; i < layer_count; i++) {
    vec4 fragment = texelFetch(layer_color_tx, ivec3(texel, i), 0);
    if (fragment.a < 0.0) {
      continue; /* back facing or no fragment: absent */
    }
    float w = strata_weights.weights[i / 4][i % 4];
    weight_sum += w;
    if (w <= 0.0) {
      continue;
    }
    sum += fragment.rgb * w;
    nearest = min(nearest, fragment.a);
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

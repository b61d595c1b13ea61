/* Strata comparison mode (the paper's Figure 3), resolve of the plain alpha blend: the
 * accumulation target holds premultiplied linear rgb and coverage alpha, blended "over" in
 * submission order by strata_layer_frag.glsl; this pass writes straight-alpha sRGB like the
 * CPU renderer's alpha_blend_tile (native/src/render/alpha_blend.cpp, keep in sync). No depth is
 * known per pixel here, so out_depth is 0: the comparison image is drawn over the scene. */

void main()
{
  ivec2 texel = ivec2(screen_uv * vec2(textureSize(accum_tx, 0)));
  vec4 d = texelFetch(accum_tx, texel, 0);
  if (d.a <= 0.0) {
    out_color = vec4(0.0);
    out_depth = 1.0;
    return;
  }
  vec3 c = d.rgb / d.a;
  c = vec3(isnan(c.r) ? 0.0 : c.r, isnan(c.g) ? 0.0 : c.g, isnan(c.b) ? 0.0 : c.b);
  out_color = vec4(strata_linear_to_srgb3(c), d.a);
  out_depth = 0.0;
}

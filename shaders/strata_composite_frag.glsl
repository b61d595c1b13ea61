/* Strata: the layer view's composite over Blender's viewport. composite_tx holds the CPU
 * renderer's kind of pixel (sRGB, straight alpha); Blender's viewport overlay target stores
 * sRGB and takes linear values from shaders (as its builtin shaders do with
 * blender_srgb_to_framebuffer_space), so the colour is decoded here and the target encodes
 * it again: the screen shows the composite's sRGB value. gl_FragDepth is the nearest
 * contributing layer's depth, so objects in front of the artifact still hide it. */

void main()
{
  ivec2 texel = ivec2(screen_uv * vec2(textureSize(composite_tx, 0)));
  vec4 c = texelFetch(composite_tx, texel, 0);
  if (c.a <= 0.0) {
    discard;
  }
  out_color = vec4(strata_srgb_to_linear3(c.rgb), c.a);
  gl_FragDepth = texelFetch(composite_depth_tx, texel, 0).r;
}

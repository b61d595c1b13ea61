/* Strata: one triangle that covers the whole target (the resolve and composite passes).
 * screen_uv is (pixel + 0.5) / size at pixel centres, so texelFetch(ivec2(screen_uv * size))
 * reads the pixel under the fragment whatever the target's origin. */

void main()
{
  screen_uv = pos * 0.5 + 0.5;
  gl_Position = vec4(pos, 0.0, 1.0);
}

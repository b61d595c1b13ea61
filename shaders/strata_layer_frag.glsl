/* Strata layer view, geometry pass (fragment stage).
 *
 * Algorithm (ARCHITECTURE.md §4; the paper "Multiple Material Layer Visualization for Cultural
 * Heritage Artifacts", §3.2): the Rule needs only each layer's *nearest* fragment, so every
 * layer is drawn on its own with an ordinary depth test (LESS: on equal depth the first
 * submitted triangle stays, like the CPU renderer) into its own slice of an array texture.
 * The surviving fragment stores
 *     rgb = its shaded colour (linear), a = window depth if front facing, -2 if back facing
 * and the slice is cleared to (0, 0, 0, -1) (no fragment). A back-facing nearest fragment
 * (we look through a hole in the layer) makes the layer absent, so it is not shaded at all;
 * with a section on it is where the layer contains the cut, and the resolve draws the cap.
 *
 * The section (docs/section.md): fragments on the plane's removed side are discarded, in both
 * modes, as the CPU renderer clips the triangles against the plane (native/src/render/raster.cpp).
 * strata_resolve_frag.glsl then applies the selection rule and the weights.
 *
 * With opacity >= 0 the same stage serves the comparison mode (the paper's Figure 3): every
 * fragment of both facings, no depth test, premultiplied "over" blending in submission order,
 * one opacity for every fragment (native/src/render/alpha_blend.cpp with blend_opacity).
 *
 * Shading mirrors shade_fragment in native/src/render/material.cpp (keep in sync). */

void main()
{
  bool front = gl_FrontFacing;
  float opacity = material_factors.w;
  int map_flags = map_info.x;
  int shading_mode = int(strata_view.camera_back.w + 0.5);
  if (dot(strata_view.section_plane, vec4(world_position, 1.0)) > 0.0) {
    discard; /* sawn off (no section: the plane is all 0) */
  }
  if (opacity < 0.0 && !front) {
    out_color = vec4(0.0, 0.0, 0.0, -2.0);
    return;
  }
  bool has_uvs = (map_flags & 256) != 0;
  bool textured = shading_mode == 2 && has_uvs;
  vec3 normal = strata_normalize(world_normal);
  vec3 to_viewer = strata_view.camera_position.w > 0.5 ?
                       strata_normalize(strata_view.camera_position.xyz - world_position) :
                       strata_view.camera_back.xyz;
  if (!front) {
    normal = -normal; /* seen from inside (alpha blending draws back faces) */
  }

  vec3 base_color = base_color_factor.rgb;
  float roughness = material_factors.x;
  float metallic = material_factors.y;
  float occlusion = 1.0;
  if (textured) {
    if ((map_flags & 1) != 0) {
      base_color *= strata_sample(base_color_tx, corner_uv).rgb;
    }
    if ((map_flags & 4) != 0) {
      roughness *= strata_sample(roughness_tx, corner_uv)[map_info.y];
    }
    if ((map_flags & 8) != 0) {
      metallic *= strata_sample(metallic_tx, corner_uv)[map_info.z];
    }
    if ((map_flags & 16) != 0) {
      occlusion = strata_sample(occlusion_tx, corner_uv)[map_info.w];
    }
  }
  vec3 shading_normal = normal;
  if (shading_mode != 0 && has_uvs && (map_flags & 2) != 0) {
    vec3 tangent = front ? world_tangent.xyz : -world_tangent.xyz;
    vec3 texel = strata_sample(normal_tx, corner_uv).rgb;
    shading_normal = strata_perturb_normal(normal, tangent, world_tangent.w, texel, material_factors.z);
  }

  /* an RTI layer: the RTI's colour for the panel's light where it saw the surface
   * (rti_shade_fragment in native/src/render/rti_shade.cpp) */
  vec3 color;
  if (!(shading_mode != 0 && has_uvs &&
        strata_rti_layer_color(rti_coefficients_tx, corner_uv, strata_rti.weights, strata_rti.light,
                               strata_rti.params, strata_rti.info, color)))
  {
    color = strata_shade(base_color, roughness, metallic, occlusion, shading_normal, to_viewer);
  }
  if (tint.a > 0.0) {
    vec3 tinted = tint.rgb * strata_diffuse_lighting(shading_normal, to_viewer, occlusion);
    color = mix(color, tinted, min(tint.a, 1.0));
  }
  if (opacity < 0.0) {
    out_color = vec4(color, gl_FragCoord.z);
  }
  else {
    out_color = vec4(color * opacity, opacity);
  }
}

/* Strata layer view, geometry pass (vertex stage): one layer's world-space triangles, indexed
 * (native/src/render/viewport_mesh.cpp shares a vertex between corners with equal attributes,
 * so each corner gets exactly its own normal, UV and tangent), projected with the region's
 * perspective matrix (window_matrix x view_matrix), the same matrix the CPU renderer gets.
 * Attributes are interpolated perspective-correctly, as the CPU renderer does. */

void main()
{
  world_position = pos;
  world_normal = nor;
  corner_uv = uv;
  world_tangent = tan;
  gl_Position = strata_view.view_projection * vec4(pos, 1.0);
}

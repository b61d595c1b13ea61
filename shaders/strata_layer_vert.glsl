/* Strata layer view, geometry pass (vertex stage): one layer's world-space triangles, one vertex
 * per corner (native/src/render/viewport_mesh.cpp expands them), projected with the region's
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

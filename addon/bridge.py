# SPDX-License-Identifier: GPL-3.0-or-later
"""Blender data -> flat buffers for the native core.

Every layer mesh is taken from the evaluated depsgraph (modifiers applied), in world space,
triangulated (loop triangles), read with ``foreach_get`` into ``array.array`` buffers: no
per-vertex Python loop and no numpy. The dict keys are those of ``strata::MeshView``
(native/include/strata/mesh.hpp) so ``_strata`` functions take it as it is.
"""

from array import array

import bpy

_HAS_CORNER_NORMALS = "corner_normals" in bpy.types.Mesh.bl_rna.properties  # Blender 4.1+


def floats(count):
    """A zeroed float32 buffer of ``count`` values (fast: repeats one item)."""
    return array("f", [0.0]) * count


def ints(count):
    """A zeroed int32 buffer of ``count`` values."""
    return array("i", [0]) * count


def layer_objects(scene):
    """The scene's layer objects (meshes marked as layers), outermost first (by layer index,
    then name, so the order is stable)."""
    found = [o for o in scene.objects if o.type == "MESH" and o.strata.is_layer]
    return sorted(found, key=lambda o: (o.strata.layer_index, o.name))


def window_objects(scene):
    """The scene's window empties, by name."""
    found = [o for o in scene.objects if o.type == "EMPTY" and o.strata.is_window]
    return sorted(found, key=lambda o: o.name)


def window_matrix(obj):
    """4x4 world matrix (mathutils) that maps the cube [-1, 1]^3 to the window's box:
    the empty's display size scales its cube."""
    from mathutils import Matrix

    return obj.matrix_world @ Matrix.Scale(obj.empty_display_size, 4)


def matrix_rows(matrix):
    """A mathutils matrix as 16 float32, row-major (the native core's convention)."""
    return array("f", [v for row in matrix for v in row])


def mesh_arrays(obj, depsgraph, *, uvs=True, normals=True, tangents=False):
    """The evaluated, world-space, triangulated mesh of ``obj`` as a dict of buffers.

    Keys: positions, tri_vertices, tri_loops, tri_materials, material_count, and when asked
    for and available loop_uvs (active UV map), loop_normals (split/corner normals),
    loop_tangents (xyz + bitangent sign, needs a UV map; skipped if Blender cannot compute them,
    e.g. for n-gons). The mesh Blender builds for this is freed before returning.
    """
    obj_eval = obj.evaluated_get(depsgraph)
    mesh = obj_eval.to_mesh(preserve_all_data_layers=False, depsgraph=depsgraph)
    try:
        matrix = obj_eval.matrix_world
        mesh.transform(matrix)
        if matrix.determinant() < 0.0:
            mesh.flip_normals()  # a mirrored object keeps its outside outward
        mesh.calc_loop_triangles()
        vertex_count, loop_count = len(mesh.vertices), len(mesh.loops)
        triangle_count = len(mesh.loop_triangles)

        out = {
            "positions": floats(vertex_count * 3),
            "tri_vertices": ints(triangle_count * 3),
            "tri_loops": ints(triangle_count * 3),
            "tri_materials": ints(triangle_count),
            "material_count": max(1, len(obj_eval.material_slots)),
        }
        mesh.vertices.foreach_get("co", out["positions"])
        mesh.loop_triangles.foreach_get("vertices", out["tri_vertices"])
        mesh.loop_triangles.foreach_get("loops", out["tri_loops"])
        mesh.loop_triangles.foreach_get("material_index", out["tri_materials"])
        # material slots may have been removed while faces still point at them
        if len(obj_eval.material_slots) == 0:
            out["tri_materials"] = ints(triangle_count)
        else:
            last = out["material_count"] - 1
            if triangle_count and max(out["tri_materials"]) > last:
                out["tri_materials"] = array("i", (min(m, last) for m in out["tri_materials"]))

        uv_layer = mesh.uv_layers.active
        if uvs and uv_layer is not None:
            out["loop_uvs"] = floats(loop_count * 2)
            uv_layer.data.foreach_get("uv", out["loop_uvs"])
        if tangents and uv_layer is not None:
            try:
                mesh.calc_tangents(uvmap=uv_layer.name)
            except RuntimeError:
                pass  # n-gons: the renderer derives tangents from the UVs itself
            else:
                xyz, sign = floats(loop_count * 3), floats(loop_count)
                mesh.loops.foreach_get("tangent", xyz)
                mesh.loops.foreach_get("bitangent_sign", sign)
                packed = floats(loop_count * 4)
                for axis in range(3):
                    packed[axis::4] = xyz[axis::3]
                packed[3::4] = sign
                out["loop_tangents"] = packed
        if normals:
            out["loop_normals"] = floats(loop_count * 3)
            if _HAS_CORNER_NORMALS:
                mesh.corner_normals.foreach_get("vector", out["loop_normals"])
            else:
                if not (tangents and "loop_tangents" in out):
                    mesh.calc_normals_split()
                mesh.loops.foreach_get("normal", out["loop_normals"])
        return out
    finally:
        obj_eval.to_mesh_clear()


def oriented_volume(obj):
    """Volume of the object's oriented bounding box in world units (its local bounds scaled
    by the world matrix): the fallback measure for ordering layers outermost first."""
    corners = obj.bound_box
    size = [max(c[i] for c in corners) - min(c[i] for c in corners) for i in range(3)]
    return abs(obj.matrix_world.determinant()) * size[0] * size[1] * size[2]

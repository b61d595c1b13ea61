# SPDX-License-Identifier: GPL-3.0-or-later
"""Blender data -> flat buffers for the native core.

Every layer mesh is taken from the evaluated depsgraph (modifiers applied), in world space,
triangulated (loop triangles), read with ``foreach_get`` into ``array.array`` buffers: no
per-vertex Python loop and no numpy. The dict keys are those of ``strata::MeshView``
(native/include/strata/mesh.hpp) so ``_strata`` functions take it as it is.
"""

import zlib
from array import array

import bpy

from . import _strata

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
    for and available loop_uvs (active UV map), loop_normals (split/corner normals, world
    space), loop_tangents (xyz + bitangent sign, needs a UV map; skipped if Blender cannot
    compute them, e.g. for n-gons; slow, so off by default: the renderer derives tangents from
    the UVs). Only Blender's own polygon arrays are read here (foreach_get is a per-item copy,
    loop triangles and split normals are the slow ones); the native prepare_mesh transforms,
    triangulates exactly as Blender's loop triangles and computes the corner normals.
    """
    prepare, finish = mesh_reading(obj, depsgraph, uvs=uvs, normals=normals, tangents=tangents)
    return finish(prepare())


def mesh_reading(obj, depsgraph, *, uvs=True, normals=True, tangents=False, sources=None):
    """mesh_arrays in two steps: reads Blender's arrays now and returns (prepare, finish):
    ``prepare()`` is the native prepare_mesh, which touches no Blender data and releases the GIL,
    so it may run on another thread while this one reads the next mesh; ``finish(prepared)``
    adds the UVs (and tangents) on this thread and returns mesh_arrays' dict. With a list as
    ``sources``, every array read from Blender is appended to it, in one order (None for one not
    read), and finally the world matrix: what mesh_fingerprint sums up."""
    obj_eval = obj.evaluated_get(depsgraph)
    mesh = obj_eval.data  # the evaluated mesh: modifiers applied, nothing copied
    vertex_count, loop_count, face_count = len(mesh.vertices), len(mesh.loops), len(mesh.polygons)
    material_count = max(1, len(obj_eval.material_slots))
    positions = floats(vertex_count * 3)
    loop_vertices = ints(loop_count)
    starts, totals = ints(face_count), ints(face_count)
    mesh.vertices.foreach_get("co", positions)
    mesh.loops.foreach_get("vertex_index", loop_vertices)
    mesh.polygons.foreach_get("loop_start", starts)
    mesh.polygons.foreach_get("loop_total", totals)
    face_materials = None  # one material (the common case): every face uses slot 0
    if material_count > 1:
        face_materials = ints(face_count)
        mesh.polygons.foreach_get("material_index", face_materials)
    extra = {}
    if normals:
        extra.update(_normal_arrays(obj_eval, mesh))
    matrix = matrix_rows(obj_eval.matrix_world)
    if sources is not None:
        sources.extend((positions, loop_vertices, starts, totals, face_materials, *extra.values()))

    def prepare():
        return _strata.prepare_mesh(positions, loop_vertices, starts, totals, matrix=matrix,
                                    face_materials=face_materials, material_count=material_count, normals=normals,
                                    **extra)

    def finish(out):
        uv_layer = mesh.uv_layers.active
        if uvs and uv_layer is not None:
            out["loop_uvs"] = floats(loop_count * 2)
            uv_layer.data.foreach_get("uv", out["loop_uvs"])
        if tangents and uv_layer is not None:
            packed = _world_tangents(obj_eval, uv_layer.name, loop_count)
            if packed is not None:
                out["loop_tangents"] = packed
        if sources is not None:
            sources.extend((out.get("loop_uvs"), matrix))
        return out

    return prepare, finish


def fingerprint_of(sources):
    """One number for mesh_reading's ``sources``: equal numbers, equal arrays read (CRC-32 of
    each, chained; about 5 ms for 250,000 triangles)."""
    crc = 0
    for values in sources:
        crc = zlib.crc32(b"-" if values is None else b"+%d" % len(values), crc)
        if values is not None:
            crc = zlib.crc32(memoryview(values).cast("B"), crc)
    return crc


def mesh_fingerprint(obj, depsgraph, *, uvs=True, normals=True):
    """fingerprint_of what mesh_arrays would read from Blender for ``obj`` now, without the native
    work: whether a mesh read before still holds (the live view's check after a tagged update)."""
    sources = []
    _prepare, finish = mesh_reading(obj, depsgraph, uvs=uvs, normals=normals, sources=sources)
    finish({})
    return fingerprint_of(sources)


def _normal_arrays(obj_eval, mesh):
    """The normal inputs of prepare_mesh: Blender's corner normals where they are cheap to read
    (4.1+) or needed (custom / auto-smooth normals in 3.x), else the smooth flags, from which
    prepare_mesh builds the same corner normals."""
    loop_count, face_count = len(mesh.loops), len(mesh.polygons)
    if _HAS_CORNER_NORMALS:
        corner = floats(loop_count * 3)
        mesh.corner_normals.foreach_get("vector", corner)
        return {"corner_normals": corner}
    if mesh.has_custom_normals or getattr(mesh, "use_auto_smooth", False):
        copy = obj_eval.to_mesh()
        try:
            copy.calc_normals_split()
            corner = floats(loop_count * 3)
            copy.loops.foreach_get("normal", corner)
        finally:
            obj_eval.to_mesh_clear()
        return {"corner_normals": corner}
    # vertex and face normals are computed natively (angle-weighted, as Blender does): reading
    # Blender's would cost more than computing them
    smooth = array("b", [0]) * face_count
    mesh.polygons.foreach_get("use_smooth", smooth)
    return {"face_smooth": smooth}


def _world_tangents(obj_eval, uv_name, loop_count):
    """Blender's MikkTSpace tangents in world space (xyz + bitangent sign per loop), or None."""
    copy = obj_eval.to_mesh()
    try:
        matrix = obj_eval.matrix_world
        copy.transform(matrix)
        try:
            copy.calc_tangents(uvmap=uv_name)
        except RuntimeError:
            return None  # n-gons: the renderer derives tangents from the UVs itself
        xyz, sign = floats(loop_count * 3), floats(loop_count)
        copy.loops.foreach_get("tangent", xyz)
        copy.loops.foreach_get("bitangent_sign", sign)
        if matrix.determinant() < 0.0:
            sign = array("f", (-s for s in sign))  # a mirror flips the tangent frame's handedness
        packed = floats(loop_count * 4)
        for axis in range(3):
            packed[axis::4] = xyz[axis::3]
        packed[3::4] = sign
        return packed
    finally:
        obj_eval.to_mesh_clear()


def oriented_volume(obj):
    """Volume of the object's oriented bounding box in world units (its local bounds scaled
    by the world matrix): the fallback measure for ordering layers outermost first."""
    corners = obj.bound_box
    size = [max(c[i] for c in corners) - min(c[i] for c in corners) for i in range(3)]
    return abs(obj.matrix_world.determinant()) * size[0] * size[1] * size[2]

# SPDX-License-Identifier: GPL-3.0-or-later
"""CT / X-ray volumes -> inner material layers.

``strata.import_volume`` reads a volume and one density threshold per material and makes one
closed layer mesh per threshold, outermost (lowest threshold) first, marked as Strata layers so
they go straight into the layer view and the print export:

- a folder of TIFF slices, a multi-page .tif, MetaImage .mhd/.mha, or a headerless .raw with its
  dimensions: the native reader and mesher (marching tetrahedra: closed, manifold, outward),
  with optional Taubin smoothing and decimation to a triangle budget;
- OpenVDB .vdb: Blender's own volume import and its Volume to Mesh modifier (applied), after a
  check of the file's structure (vdb_file) that Blender's reader needs.

Voxel size and unit are honoured: the file's spacing (or the operator's) in the chosen unit is
converted to scene units (Blender's unit scale).
"""

import os
from array import array
from contextlib import contextmanager

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatVectorProperty, IntProperty, IntVectorProperty, StringProperty
from bpy.types import Operator, Panel
from bpy_extras.io_utils import ImportHelper
from mathutils import Matrix, Vector

from . import _strata
from .pure import vdb_file
from .registration import StrataSubPanel, class_registration

UNITS = (
    ("UM", "Micrometres", "Voxel sizes in micrometres", 1e-6),
    ("MM", "Millimetres", "Voxel sizes in millimetres (MetaImage's convention)", 1e-3),
    ("CM", "Centimetres", "Voxel sizes in centimetres", 1e-2),
    ("M", "Metres", "Voxel sizes in metres", 1.0),
)
RAW_TYPES = ("UINT8", "INT8", "UINT16", "INT16", "UINT32", "INT32", "FLOAT32", "FLOAT64")
LAYER_COLORS = ((0.80, 0.55, 0.35), (0.35, 0.60, 0.85), (0.85, 0.80, 0.35), (0.55, 0.80, 0.45),
                (0.80, 0.40, 0.60), (0.50, 0.50, 0.50))


class VolumeError(Exception):
    pass


def parse_thresholds(text):
    """'500, 1200 3000' -> [500.0, 1200.0, 3000.0] (commas, semicolons or spaces between numbers)."""
    values = []
    for token in text.replace(",", " ").replace(";", " ").split():
        try:
            values.append(float(token))
        except ValueError:
            raise VolumeError(f"thresholds: '{token}' is not a number") from None
    if not values:
        raise VolumeError("thresholds: give one density threshold per material, e.g. '500, 2000'")
    if len(set(values)) != len(values):
        raise VolumeError("thresholds: each material needs its own threshold (one is given twice)")
    return sorted(values)


def scene_units_per(unit, scene):
    """Scene units in one ``unit`` (Blender shows 1 unit as scale_length metres)."""
    metres = next(u[3] for u in UNITS if u[0] == unit)
    scale = scene.unit_settings.scale_length or 1.0
    return metres / scale


def _layer_material(index):
    name = f"Strata Volume Layer {index}"
    material = bpy.data.materials.get(name)
    if material is None:
        material = bpy.data.materials.new(name)
        material.use_nodes = True
        principled = next((n for n in material.node_tree.nodes if n.type == "BSDF_PRINCIPLED"), None)
        color = LAYER_COLORS[index % len(LAYER_COLORS)]
        if principled is not None:
            principled.inputs["Base Color"].default_value = (*color, 1.0)
        material.diffuse_color = (*color, 1.0)
    return material


def _mesh_from_arrays(name, positions, triangles):
    """A Blender mesh from flat float32 positions and int32 triangle indices (foreach_set, no loops)."""
    mesh = bpy.data.meshes.new(name)
    vertex_count, triangle_count = len(positions) // 3, len(triangles) // 3
    mesh.vertices.add(vertex_count)
    mesh.vertices.foreach_set("co", positions)
    mesh.loops.add(triangle_count * 3)
    mesh.loops.foreach_set("vertex_index", triangles)
    mesh.polygons.add(triangle_count)
    mesh.polygons.foreach_set("loop_start", array("i", range(0, triangle_count * 3, 3)))
    try:
        mesh.polygons.foreach_set("loop_total", array("i", [3]) * triangle_count)
    except (AttributeError, RuntimeError, TypeError):
        pass  # Blender 4.x derives it from loop_start
    mesh.update(calc_edges=True)
    return mesh


def _triangle_count(mesh):
    """Triangles of a mesh of any polygons (Volume to Mesh makes quads)."""
    sizes = array("i", [0]) * len(mesh.polygons)
    mesh.polygons.foreach_get("loop_total", sizes)
    return sum(sizes) - 2 * len(sizes)


def _mark_layer(obj, index):
    obj.strata.is_layer = True
    obj.strata.layer_index = index
    obj.data.materials.append(_layer_material(index))


def _collection(context, name):
    collection = bpy.data.collections.new(name)
    context.scene.collection.children.link(collection)
    return collection


def import_native(context, path, thresholds, *, unit, spacing, smooth, max_triangles, raw_dimensions=None,
                  raw_type="UINT16", raw_big_endian=False):
    """TIFF stacks, MetaImage and raw through the native reader and mesher. Returns the layer objects."""
    options = {"smooth": smooth, "max_triangles": max_triangles}
    if spacing is not None:
        options["spacing"] = tuple(spacing)
    if raw_dimensions is not None:
        options.update(raw_dimensions=tuple(raw_dimensions), raw_type=raw_type, raw_big_endian=raw_big_endian)
    try:
        result = _strata.volume_layers(path, thresholds, **options)
    except _strata.Error as error:
        raise VolumeError(str(error)) from None
    factor = scene_units_per(unit, context.scene)
    name = os.path.splitext(os.path.basename(os.path.normpath(path)))[0] or "Volume"
    collection = _collection(context, name)
    objects = []
    for index, layer in enumerate(result["layers"]):
        positions = layer["positions"]
        if factor != 1.0:
            positions = array("f", (v * factor for v in positions))
        mesh = _mesh_from_arrays(f"{name} {layer['threshold']:g}", positions, layer["triangles"])
        obj = bpy.data.objects.new(mesh.name, mesh)
        collection.objects.link(obj)
        _mark_layer(obj, index)
        obj["strata_threshold"] = layer["threshold"]
        objects.append(obj)
    return objects, result


def import_vdb(context, path, thresholds, *, grid_name="density", unit="MM", spacing=None, smooth=0,
               max_triangles=0):
    """OpenVDB through Blender: its volume import, then one applied Volume to Mesh per threshold.

    The file's structure is checked first (vdb_file): Blender aborts or hangs on some damaged
    files. The grid's transform is read in ``unit`` (``spacing`` overrides its voxel size) and
    placed as OpenVDB places voxels (a voxel's centre at its index times the voxel size; Blender's
    Volume to Mesh puts it half a voxel further). On any failure the scene is left as it was."""
    try:
        grids = vdb_file.read_grids(path)
    except vdb_file.VdbFileError as error:
        raise VolumeError(f"the file {error}") from None
    found = next((g for g in grids if g.name == grid_name), None)
    if found is None:
        names = ", ".join(f"'{g.name}' ({g.value_type})" for g in grids)
        raise VolumeError(f"the OpenVDB file has no '{grid_name}' grid (it has {names}); set Grid to the "
                          "grid of densities")
    if not found.is_scalar:
        raise VolumeError(f"grid '{grid_name}' holds {found.value_type} values, not one density per voxel")
    with _undo_on_error():
        before = set(bpy.data.objects)
        try:
            bpy.ops.object.volume_import(filepath=path, align="WORLD", location=(0.0, 0.0, 0.0))
        except RuntimeError as error:
            raise VolumeError(f"Blender could not import the OpenVDB file ({error})") from None
        created = [o for o in bpy.data.objects if o not in before and o.type == "VOLUME"]
        if not created:
            raise VolumeError("Blender's volume import could not read the OpenVDB file")
        volume = created[0]
        grid = volume.data.grids.get(grid_name) if volume.data.grids.load() else None
        if grid is None or not grid.load():
            raise VolumeError(f"Blender could not load grid '{grid_name}' "
                              f"({volume.data.grids.error_message or 'damaged data'})")
        index_to_object = Matrix(grid.matrix_object)
        factor = scene_units_per(unit, context.scene)
        voxel = [index_to_object.col[i].to_3d().length for i in range(3)]
        if not all(v > 0.0 for v in voxel):
            raise VolumeError(f"grid '{grid_name}' has a degenerate transform (voxel size {voxel})")
        scale = [factor * (spacing[i] / voxel[i] if spacing else 1.0) for i in range(3)]
        half_voxel = index_to_object.to_3x3() @ Vector((-0.5, -0.5, -0.5))
        volume.matrix_world = Matrix.Diagonal((*scale, 1.0)) @ Matrix.Translation(half_voxel)
        name = os.path.splitext(os.path.basename(path))[0]
        return layers_from_volume_object(context, volume, grid_name, thresholds, name, smooth=smooth,
                                         max_triangles=max_triangles)


@contextmanager
def _undo_on_error():
    """Removes every object, mesh, volume, material and collection made inside, if it raises."""
    kinds = (bpy.data.objects, bpy.data.meshes, bpy.data.volumes, bpy.data.materials, bpy.data.collections)
    before = [set(kind) for kind in kinds]
    try:
        yield
    except BaseException:
        for kind, old in zip(kinds, before):
            for item in [i for i in kind if i not in old]:
                kind.remove(item)
        raise


def _refined(mesh, smooth, max_triangles):
    """A new mesh: ``mesh`` triangulated, smoothed and decimated by the native code (as native
    layers are); ``mesh`` itself where neither is asked for."""
    mesh.calc_loop_triangles()
    if smooth == 0 and not 0 < max_triangles < len(mesh.loop_triangles):
        return mesh
    positions = array("f", [0.0]) * (3 * len(mesh.vertices))
    mesh.vertices.foreach_get("co", positions)
    triangles = array("i", [0]) * (3 * len(mesh.loop_triangles))
    mesh.loop_triangles.foreach_get("vertices", triangles)
    try:
        result = _strata.volume_refine_mesh({"positions": positions, "tri_vertices": triangles}, smooth=smooth,
                                            max_triangles=max_triangles)
    except _strata.Error as error:
        raise VolumeError(str(error)) from None
    return _mesh_from_arrays(mesh.name, result["positions"], result["triangles"])


def _volume_to_mesh_correction(obj, volume, grid_name):
    """Blender 5.0+'s Volume to Mesh puts its surface half a voxel lower on every axis than 4.x
    did and than OpenVDB's convention (voxel i's centre at i * voxel size, which Blender's own
    grid transform still states): the translation by half a voxel that undoes it, measured on a
    sphere phantom (tests/blender/test_volume.py) in bpy 4.5, 5.0 and 5.3. In the space of the
    layer object ``obj``'s mesh: the grid's index space through the volume object's transform.
    ``volume`` is the evaluated object, whose grids include those its modifiers make."""
    grids = volume.data.grids
    grid = grids.get(grid_name) if grids.load() else None
    if grid is None:  # the modifier made a mesh from it just now, so this is never expected
        raise VolumeError(f"grid '{grid_name}' cannot be read from the volume")
    index_to_mesh = obj.matrix_world.inverted() @ volume.matrix_world @ grid.matrix_object
    linear = index_to_mesh.to_3x3()
    return Matrix.Translation(linear @ Vector((0.5, 0.5, 0.5)))


def layers_from_volume_object(context, volume, grid_name, thresholds, name, *, smooth=0, max_triangles=0):
    """One layer mesh per threshold (ascending: outermost first) from a Blender volume object, by
    Volume to Mesh modifiers (voxel size and transform are the volume's own), applied, then
    smoothed and decimated to ``max_triangles`` (0: all) as the native layers are."""
    with _undo_on_error():
        collection = _collection(context, name)
        objects = []
        for index, threshold in enumerate(sorted(thresholds)):
            obj = bpy.data.objects.new(f"{name} {threshold:g}", bpy.data.meshes.new(f"{name} {threshold:g}"))
            collection.objects.link(obj)
            modifier = obj.modifiers.new("Volume to Mesh", "VOLUME_TO_MESH")
            modifier.object = volume
            modifier.grid_name = grid_name
            modifier.threshold = threshold
            modifier.resolution_mode = "GRID"
            depsgraph = context.evaluated_depsgraph_get()
            depsgraph.update()
            mesh = bpy.data.meshes.new_from_object(obj.evaluated_get(depsgraph))
            obj.modifiers.clear()
            if bpy.app.version >= (5, 0, 0):
                mesh.transform(_volume_to_mesh_correction(obj, volume.evaluated_get(depsgraph), grid_name))
            old, obj.data = obj.data, mesh
            bpy.data.meshes.remove(old)
            if len(mesh.polygons) == 0:
                raise VolumeError(f"threshold {threshold:g}: no voxel of grid '{grid_name}' reaches it")
            refined = _refined(mesh, smooth, max_triangles)
            if refined is not mesh:
                obj.data = refined
                bpy.data.meshes.remove(mesh)
            _mark_layer(obj, index)
            obj["strata_threshold"] = threshold
            objects.append(obj)
        volume.hide_set(True)
        volume.hide_render = True
        return objects


class STRATA_OT_import_volume(Operator, ImportHelper):
    """Make inner material layers from a CT / X-ray volume: one closed layer mesh per density
    threshold, outermost first"""

    bl_idname = "strata.import_volume"
    bl_label = "Import CT Volume"
    bl_options = {"REGISTER", "UNDO"}

    filter_glob: StringProperty(default="*.mhd;*.mha;*.tif;*.tiff;*.raw;*.vdb", options={"HIDDEN"})
    filepath: StringProperty(name="Volume", description="A TIFF stack (a slice or its folder), a multi-page "
                             ".tif, MetaImage .mhd/.mha, a .raw, or OpenVDB .vdb", default="", subtype="FILE_PATH")
    thresholds: StringProperty(name="Thresholds", description="One density threshold per material, e.g. "
                               "'500, 2000': each becomes a layer (the lowest is the outermost)", default="")
    unit: EnumProperty(name="Unit", description="Unit of the voxel size", items=[u[:3] for u in UNITS],
                       default="MM")
    voxel_size: FloatVectorProperty(name="Voxel Size", description="Voxel size along x, y, z in the unit above "
                                    "(0: from the file; TIFF slices carry none, so 1)", size=3,
                                    default=(0.0, 0.0, 0.0), min=0.0)
    whole_folder: BoolProperty(name="Whole Folder", description="A TIFF slice stands for every slice in its "
                               "folder", default=True)
    smooth: IntProperty(name="Smoothing", description="Taubin smoothing iterations (no shrinking)", default=0,
                        min=0, max=200)
    max_triangles: IntProperty(name="Triangle Budget", description="At most this many triangles per layer "
                               "(0: keep every triangle)", default=200000, min=0)
    raw_dimensions: IntVectorProperty(name="Raw Dimensions", description="Voxels along x, y, z of a headerless "
                                      ".raw file", size=3, default=(0, 0, 0), min=0)
    raw_type: EnumProperty(name="Raw Type", description="Voxel type of a headerless .raw file",
                           items=[(t, t.title(), f"{t} voxels") for t in RAW_TYPES], default="UINT16")
    raw_big_endian: BoolProperty(name="Big Endian", description="The .raw file's bytes are big-endian",
                                 default=False)
    grid: StringProperty(name="Grid", description="The grid of densities in an OpenVDB .vdb file",
                         default="density")

    def execute(self, context):
        path = bpy.path.abspath(self.filepath)
        try:
            thresholds = parse_thresholds(self.thresholds)
            extension = os.path.splitext(path)[1].lower()
            spacing = tuple(self.voxel_size) if all(v > 0 for v in self.voxel_size) else None
            if extension == ".vdb":
                objects = import_vdb(context, path, thresholds, grid_name=self.grid, unit=self.unit,
                                     spacing=spacing, smooth=self.smooth, max_triangles=self.max_triangles)
                detail = f" from grid '{self.grid}'"
            else:
                if extension in (".tif", ".tiff") and self.whole_folder and os.path.isfile(path):
                    folder = os.path.dirname(path)
                    slices = [f for f in os.listdir(folder) if f.lower().endswith((".tif", ".tiff"))]
                    if len(slices) > 1:
                        path = folder
                raw = None
                if extension == ".raw":
                    if not all(v > 0 for v in self.raw_dimensions):
                        raise VolumeError("a .raw file needs Raw Dimensions (voxels along x, y, z)")
                    raw = tuple(self.raw_dimensions)
                objects, result = import_native(context, path, thresholds, unit=self.unit, spacing=spacing,
                                                smooth=self.smooth, max_triangles=self.max_triangles,
                                                raw_dimensions=raw, raw_type=self.raw_type,
                                                raw_big_endian=self.raw_big_endian)
                nx, ny, nz = result["dimensions"]
                detail = f" from {nx} x {ny} x {nz} voxels"
        except VolumeError as error:
            self.report({"ERROR"}, f"Volume '{os.path.basename(os.path.normpath(path))}': {error}")
            return {"CANCELLED"}
        for obj in context.view_layer.objects:
            obj.select_set(False)
        for obj in objects:
            obj.select_set(True)
        context.view_layer.objects.active = objects[0]
        triangles = sum(_triangle_count(o.data) for o in objects)
        self.report({"INFO"}, f"{len(objects)} layers{detail}, {triangles} triangles")
        return {"FINISHED"}


def _menu_import(self, _context):
    self.layout.operator(STRATA_OT_import_volume.bl_idname, text="Strata CT Volume Layers")


class STRATA_PT_volume(StrataSubPanel, Panel):
    bl_label = "CT Volume"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, _context):
        self.layout.operator(STRATA_OT_import_volume.bl_idname, icon="VOLUME_DATA")


classes = (STRATA_OT_import_volume, STRATA_PT_volume)


register, unregister = class_registration(classes, menu_entries=(("TOPBAR_MT_file_import", _menu_import),))

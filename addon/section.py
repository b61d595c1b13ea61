# SPDX-License-Identifier: GPL-3.0-or-later
"""The section plane: an Empty whose local XY plane cuts the artifact (its +Z side is removed),
and the section drawing (docs/section.md).

``strata.add_section`` adds the Empty (``Object.strata.is_section``); ``strata.export_section``
cuts every layer with it in the native core and writes an SVG of the loops (millimetres, filled
with the layers' tints, a scale bar and the layer names) and a JSON of each loop's length and
area and each band's area, both or neither; ``strata.export_section_print`` writes each band on
the kept side as a closed solid (an STL per band, one 3MF with the bands in their tints). A plane
that misses the artifact writes both drawing files saying so and reports a warning, not an error.

Command line (any Blender the add-on supports)::

    blender --background artifact.blend --python-expr \\
        "import bpy; bpy.ops.strata.export_section(filepath='out/section.svg')"
"""

import os

import bpy
from bpy.props import StringProperty
from mathutils import Vector

from . import _strata, bridge, export, jobs
from .registration import StrataSubPanel, class_registration


class SectionError(Exception):
    """A problem with the scene that the user can fix; the message says what."""


def section_objects(scene):
    """The scene's section empties, by name."""
    found = [o for o in scene.objects if o.type == "EMPTY" and o.strata.is_section]
    return sorted(found, key=lambda o: o.name)


def active_section(context):
    """The section that cuts: the active object when it is a section, else the first by name."""
    active = context.view_layer.objects.active
    if active is not None and active.type == "EMPTY" and active.strata.is_section:
        return active
    sections = section_objects(context.scene)
    if not sections:
        raise SectionError("There is no section plane: add one with Add Section")
    return sections[0]


def view_plane(context):
    """The plane (a, b, c, d) that ``_strata.render`` cuts the layer view with (its side
    a x + b y + c z + d > 0 removed: the section's local +Z side), or None when the scene's
    Section View is off or there is no section. Read on every render, so moving or rotating the
    empty moves the cut. A zero-scale empty has no plane: SectionError names it."""
    if not context.scene.strata.use_section or not section_objects(context.scene):
        return None
    plane = active_section(context)
    matrix = plane.matrix_world
    if abs(matrix.to_3x3().determinant()) < 1e-12:
        raise SectionError(f"The section '{plane.name}' is scaled to zero: it has no plane to cut with")
    # a point is removed where its local z is > 0: the third row of the inverse matrix
    return tuple(float(v) for v in matrix.inverted()[2])


def section_filepath(scene, filepath):
    """The absolute .svg path: the operator's option, else section.svg in the export folder."""
    path = filepath
    if not path:
        if not scene.strata.export_dir:
            raise SectionError("No file given and no export folder set: choose a .svg file")
        path = os.path.join(scene.strata.export_dir, "section.svg")
    if path.startswith("//") and not bpy.data.filepath:
        raise SectionError(f"The path '{path}' is relative to the .blend file: save the file first "
                           "or choose an absolute path")
    path = os.path.normpath(bpy.path.abspath(path))
    if not path.lower().endswith(".svg"):
        raise SectionError(f"'{path}' is not an .svg file: the section drawing is written as SVG")
    return path


def gather_layers(scene, depsgraph):
    """One dict per layer object for ``_strata.export_section`` (outermost first)."""
    objects = bridge.layer_objects(scene)
    if not objects:
        raise SectionError("There are no layers: select the layer meshes and use Make Layers")
    return [{"name": obj.name, "layer_index": obj.strata.layer_index, "tint": tuple(obj.strata.tint),
             "mesh": bridge.mesh_arrays(obj, depsgraph, uvs=False, normals=False)} for obj in objects]


def section_arguments(context, filepath=""):
    """Everything the native section export needs, read from the scene on the main thread."""
    scene = context.scene
    plane = active_section(context)
    return {
        "layers": gather_layers(scene, context.evaluated_depsgraph_get()),
        "plane": bridge.matrix_rows(plane.matrix_world),
        "plane_name": plane.name,
        "filepath": section_filepath(scene, filepath),
        "unit_scale_mm": float(scene.unit_settings.scale_length) * 1000.0,
    }


def print_arguments(context, directory=""):
    """Everything the native sectioned print needs, read from the scene on the main thread."""
    scene = context.scene
    plane = active_section(context)
    return {
        "layers": gather_layers(scene, context.evaluated_depsgraph_get()),
        "plane": bridge.matrix_rows(plane.matrix_world),
        "plane_name": plane.name,
        "directory": export.export_directory(scene, directory),
        "unit_scale_mm": float(scene.unit_settings.scale_length) * 1000.0,
    }


class STRATA_OT_add_section(bpy.types.Operator):
    """Add a section plane: an empty whose XY plane cuts the artifact; the side its arrow (+Z)
    points to is removed"""

    bl_idname = "strata.add_section"
    bl_label = "Add Section"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        targets = bridge.layer_objects(context.scene) or [o for o in context.selected_objects if o.type == "MESH"]
        if targets:
            corners = [o.matrix_world @ Vector(c) for o in targets for c in o.bound_box]
            lo = Vector(min(c[i] for c in corners) for i in range(3))
            hi = Vector(max(c[i] for c in corners) for i in range(3))
            centre, size = (lo + hi) / 2, max((hi - lo).length / 2, 1e-3)
        else:
            centre, size = context.scene.cursor.location.copy(), 1.0
        # through the middle, level: the upper half is removed (the classic sawn-in-half view)
        plane = bpy.data.objects.new("Strata Section", None)
        plane.empty_display_type = "SINGLE_ARROW"  # the removed side; the plane's square is drawn here
        plane.empty_display_size = size
        plane.location = centre
        plane.strata.is_section = True
        context.collection.objects.link(plane)
        for obj in context.selected_objects:
            obj.select_set(False)
        plane.select_set(True)
        context.view_layer.objects.active = plane
        self.report({"INFO"}, f"Added '{plane.name}': move and rotate it; the side its arrow points to is removed")
        return {"FINISHED"}


class STRATA_OT_export_section(jobs.NativeJobOperator, bpy.types.Operator):
    """Write the section's per-layer outlines as an SVG drawing (millimetres, tints, scale bar,
    layer names) and a JSON of loop lengths and areas and band areas"""

    bl_idname = "strata.export_section"
    bl_label = "Export Section Drawing"
    bl_options = {"REGISTER"}

    filepath: StringProperty(
        name="File",
        description="The .svg file to write (the .json goes next to it); empty: section.svg in the export folder",
        default="",
        subtype="FILE_PATH",
    )

    job_title = "Section export"
    job_cancelled_message = "Section export cancelled: nothing was written"
    job_errors = (SectionError, _strata.Error, ValueError)
    job_thread_name = "strata-section"

    @classmethod
    def poll(cls, context):
        return context.scene is not None

    def run_now(self, context):
        return self.job_done(context, _strata.export_section(**section_arguments(context, self.filepath)))

    def job_call(self, context):
        return _strata.export_section, section_arguments(context, self.filepath)

    def job_done(self, context, result):
        files = ", ".join(result["files"])
        if result["empty"]:
            self.report({"WARNING"}, f"{result['notes'][0]} (wrote {files})")
            return {"FINISHED"}
        loops = sum(layer["loop_count"] for layer in result["layers"])
        notes = [n for layer in result["layers"] for n in layer["notes"]]
        note = f"; {len(notes)} note(s) in the JSON" if notes else ""
        self.report({"INFO"}, f"Section of {len(result['layers'])} layers, {loops} loops: wrote {files}{note}")
        return {"FINISHED"}


class STRATA_OT_export_section_print(jobs.NativeJobOperator, bpy.types.Operator):
    """Write each layer's band on the kept side as a closed solid: one STL per band and one 3MF
    with every band as an object of its tint (for a multi-material printer)"""

    bl_idname = "strata.export_section_print"
    bl_label = "Export Sectioned Print"
    bl_options = {"REGISTER"}

    directory: StringProperty(
        name="Folder",
        description="Folder to write into (empty: the scene's export folder)",
        default="",
        subtype="DIR_PATH",
    )

    job_title = "Sectioned print"
    job_cancelled_message = "Sectioned print cancelled: nothing was written"
    job_errors = (SectionError, export.ExportError, _strata.Error, ValueError)
    job_thread_name = "strata-section-print"

    @classmethod
    def poll(cls, context):
        return context.scene is not None

    def run_now(self, context):
        return self.job_done(context, _strata.export_section_print(**print_arguments(context, self.directory)))

    def job_call(self, context):
        return _strata.export_section_print, print_arguments(context, self.directory)

    def job_done(self, context, report):
        written = [b for b in report["bands"] if b["stl"]]
        if not written:
            self.report({"WARNING"}, report["notes"][0])
            return {"FINISHED"}
        state = "all closed" if report["watertight"] else "NOT all closed: see section_print.json"
        self.report({"INFO"}, f"Sectioned print: {len(written)} bands ({state}), {len(report['files'])} files "
                              f"in {report['seconds']:.2f} s")
        return {"FINISHED"}


class STRATA_PT_section(StrataSubPanel, bpy.types.Panel):
    bl_label = "Section"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        sections = section_objects(context.scene)
        layout.operator("strata.add_section", icon="MOD_BOOLEAN")
        if not sections:
            layout.label(text="No section plane", icon="INFO")
            return
        try:
            plane = active_section(context)
        except SectionError:
            plane = sections[0]
        layout.label(text=f"Cutting with '{plane.name}'", icon="EMPTY_SINGLE_ARROW")
        layout.prop(context.scene.strata, "use_section")
        try:
            view_plane(context)
        except SectionError as error:  # the views are drawn uncut: say why
            layout.label(text=str(error), icon="ERROR")
        layout.operator("strata.export_section", icon="EXPORT")
        layout.operator("strata.export_section_print", icon="MESH_UVSPHERE")


# --- drawing the plane: Blender draws the empty's arrow (+Z, the removed side); the square of the
# plane itself is drawn here, in every 3D View, over the scene (nothing of this runs in background)

PLANE_COLOUR = (1.0, 0.55, 0.1, 1.0)


def plane_outline(obj):
    """The section plane's square (its local XY plane, half-size = the empty's display size) as
    4 world-space corners."""
    size = obj.empty_display_size
    return [obj.matrix_world @ Vector((x * size, y * size, 0.0)) for x, y in ((-1, -1), (1, -1), (1, 1), (-1, 1))]


def _draw_planes():
    scene = bpy.context.scene
    if scene is None:
        return
    coords = []
    for obj in section_objects(scene):
        if obj.visible_get():
            corners = plane_outline(obj)
            for i in range(4):
                coords += (corners[i], corners[(i + 1) % 4])
            coords += (corners[0], corners[2], corners[1], corners[3])  # the diagonals mark the centre
    if not coords:
        return
    import gpu
    from gpu_extras.batch import batch_for_shader

    shader = gpu.shader.from_builtin("UNIFORM_COLOR")
    batch = batch_for_shader(shader, "LINES", {"pos": coords})
    shader.uniform_float("color", PLANE_COLOUR)
    gpu.state.line_width_set(2.0)
    batch.draw(shader)
    gpu.state.line_width_set(1.0)


classes = (STRATA_OT_add_section, STRATA_OT_export_section, STRATA_OT_export_section_print, STRATA_PT_section)


register, unregister = class_registration(classes, view3d_draws=((_draw_planes, "POST_VIEW"),))

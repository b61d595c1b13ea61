# SPDX-License-Identifier: GPL-3.0-or-later
"""The one-click transparent print export (paper section 3.3) and its preview.

``strata.export_print`` gathers the layers (evaluated world-space meshes, base-colour images)
and the windows, and runs the native ``_strata.export_print`` on a worker thread; a modal
timer moves Blender's progress bar and Esc cancels. From File > Export and the panel's Export
button it first opens a folder browser, as Blender's exporters do, starting in the last export's
folder (``Scene.strata.last_export_dir``); Quick Export (``quick=True``) writes into the scene's
Export Folder at once. Run from a script or in ``--background`` it works synchronously. It never
changes the layers or the user's images: everything it writes goes into the export folder, all
or nothing, and the scene only records where (``last_export_dir``, so undo covers it).

Command line (any Blender the add-on supports)::

    blender --background artifact.blend --python-expr \\
        "import bpy; bpy.ops.strata.export_print(directory='out/print')"

(the add-on must be enabled in that Blender; a failed export raises RuntimeError, so
``--python-exit-code 1`` makes Blender exit with 1). ``blender --command strata export`` (cli.py)
calls the same operator.
"""

import os

import bpy
from bpy.props import BoolProperty, IntProperty, StringProperty

from . import _strata, bridge, gather, jobs
from .pure import materials
from .registration import StrataSubPanel, class_registration

# the last export's summary per scene name, for the panel (a session's state, not saved)
_last_summary = {}

FORMATS = (("export_stl", "STL"), ("export_png", "PNG"), ("export_obj", "OBJ"), ("export_3mf", "3MF"))


class ExportError(Exception):
    """A problem with the scene's data that the user can fix; the message says what."""


# --- gathering (main thread)


def export_directory(scene, directory=""):
    """The absolute export folder: the operator's option, else the scene's setting."""
    path = directory or scene.strata.export_dir
    if not path:
        raise ExportError("No export folder: set one in the Strata panel (Print Export)")
    if path.startswith("//") and not bpy.data.filepath:
        raise ExportError(f"The export folder '{path}' is relative to the .blend file: save the file first "
                          "or choose an absolute folder")
    return os.path.normpath(bpy.path.abspath(path))


def image_source(image, pixels):
    """(base_color, color_space, bits, description) of a Blender image and its (pixels, width,
    height) for the native export."""
    pixels, width, height = pixels
    if image.is_float:
        space = "Linear Rec.709"  # float buffers hold scene-linear values
    else:
        space = image.colorspace_settings.name
        if space == "Linear":  # Blender 3.x's name
            space = "Linear Rec.709"
    channels = max(1, image.channels)
    bits = int(image.depth // channels) if image.depth else 8
    if image.is_float and image.file_format == "PNG":
        bits = 16  # Blender holds 16-bit PNGs as float buffers (depth says 32 bits per channel)
    description = image.file_format or "image"
    if image.filepath:
        description += f" '{os.path.basename(bpy.path.abspath(image.filepath))}'"
    return (pixels, width, height), space, bits, f"{description}, {bits} bits per channel"


def gather_layers(scene, depsgraph):
    """One dict per layer object for ``_strata.export_print`` (outermost first), read through the
    gatherer (gather.py: an unreadable image refuses the export, naming the layer and the image)."""
    objects = bridge.layer_objects(scene)
    if not objects:
        raise ExportError("There are no layers: select the layer meshes and use Make Layers")
    gatherer = gather.Gatherer(scene, depsgraph)
    with gather.helper_threads() as pool:
        gatherer.read_image_files(objects, pool, materials.layer_materials)  # decoded while the meshes are read
        return [_gather_layer(gatherer, obj) for obj in objects]


def _gather_layer(gatherer, obj):
    """One layer's dict for ``_strata.export_print``."""
    maps = materials.layer_materials(obj)  # the print's colours are the materials', whatever the view shows
    images = []
    for m in maps:
        if m["base_color"] is not None and m["base_color"] not in images:
            images.append(m["base_color"])
    if len(images) > 1:
        names = ", ".join(f"'{i.name}'" for i in images)
        raise ExportError(f"Layer '{obj.name}' uses {len(images)} base-colour images ({names}); the print "
                          "export writes one texture per layer: bake them into one image first")
    mesh = gatherer.mesh(obj, uvs=True, normals=False)
    layer = {
        "name": obj.name,
        "layer_index": obj.strata.layer_index,
        "mesh": mesh,
        "material_names": [m["name"] or f"material{i}" for i, m in enumerate(maps)],
        "material_colors": [tuple(m["base_color_factor"]) for m in maps],
    }
    if images:
        if "loop_uvs" not in mesh:
            raise ExportError(f"Layer '{obj.name}' has a base-colour image but no UV map: add a UV map "
                              "(or remove the image)")
        try:
            read = gatherer.image_pixels(obj, images[0])
        except gather.GatherError as error:
            raise ExportError(str(error)) from None
        base, space, bits, description = image_source(images[0], read)
        layer.update(base_color=base, color_space=space, source_bits=bits, source_description=description)
    return layer


def gather_windows(scene):
    return [{"name": obj.name, "matrix": [list(row) for row in bridge.window_matrix(obj)]}
            for obj in bridge.window_objects(scene)]


def export_arguments(context, directory="", threads=0):
    """Everything the native export needs, read from the scene on the main thread (``threads``
    0: Blender's count, ``scene.render.threads``, which is the command line's ``-t`` when given)."""
    scene = context.scene
    settings = scene.strata
    formats = tuple(name for prop, name in FORMATS if getattr(settings, prop))
    if not formats:
        raise ExportError("No format chosen: tick at least one of STL, PNG, OBJ, 3MF")
    depsgraph = context.evaluated_depsgraph_get()
    return {
        "layers": gather_layers(scene, depsgraph),
        "windows": gather_windows(scene),
        "directory": export_directory(scene, directory),
        "inset": float(settings.inset),
        "unit_scale_mm": float(scene.unit_settings.scale_length) * 1000.0,
        "formats": formats,
        "threads": int(threads or scene.render.threads),
    }


def summary_of(report):
    """A short, human summary of a report dict (also what the panel shows)."""
    layers = report["layers"]
    tri_in = sum(l["triangles_in"] for l in layers)
    tri_out = sum(l["triangles_out"] for l in layers)
    texels = sum(l["texels_rewritten"] for l in layers)
    conflicts = sum(1 for l in layers if l["tile_fallback"])
    return {
        "directory": report["directory"],
        "files": len(report["files"]),
        "triangles_in": tri_in,
        "triangles_out": tri_out,
        "texels": texels,
        "conflict_layers": conflicts,
        "watertight": report["watertight"],
        "seconds": report["seconds"],
        "skipped": sorted({w for l in layers for w in l["skipped_windows"]}),
        "text": (f"{len(report['files'])} files, {tri_in:,} -> {tri_out:,} triangles, {texels:,} texels made "
                 f"clear, {conflicts} layer(s) with UV conflicts, watertight: "
                 f"{'yes' if report['watertight'] else 'NO'} ({report['seconds']:.1f} s)"),
    }


def run_export(context, directory="", progress=None, threads=0):
    """Synchronous export: returns the report dict. Raises ExportError or _strata.Error."""
    return _strata.export_print(**export_arguments(context, directory, threads), progress=progress)


# --- operators


class STRATA_OT_export_print(jobs.NativeJobOperator, bpy.types.Operator):
    """Export the layers as colour 3D-print files (STL, PNG, OBJ+MTL, 3MF) with the windows transparent"""

    bl_idname = "strata.export_print"
    bl_label = "Export Transparent Print"
    # UNDO: a finished export records its folder in the scene (last_export_dir)
    bl_options = {"REGISTER", "UNDO"}

    # SKIP_SAVE: Blender would reuse the last browsed folder for the next call, Quick Export
    # included; the browser starts in the scene's last_export_dir instead
    directory: StringProperty(
        name="Folder",
        description="Folder to write into (empty: the scene's Export Folder)",
        default="",
        subtype="DIR_PATH",
        options={"SKIP_SAVE"},
    )
    quick: BoolProperty(
        name="Quick Export",
        description="Write into the scene's Export Folder (or the given folder) without opening a file browser",
        default=False,
        options={"HIDDEN", "SKIP_SAVE"},  # set by the panel's button; the browser shows only Threads
    )
    threads: IntProperty(
        name="Threads",
        description="CPU threads of the export (0: Blender's count, from -t or the scene's render settings)",
        default=0,
        min=0,
        max=1024,
        options={"SKIP_SAVE"},
    )
    # the file browser shows folders and the files an export writes, so a folder that already
    # holds an export (which a new one replaces) can be told from an empty one
    filter_folder: BoolProperty(default=True, options={"HIDDEN", "SKIP_SAVE"})
    filter_glob: StringProperty(default="*.stl;*.png;*.obj;*.mtl;*.3mf;*.json", options={"HIDDEN", "SKIP_SAVE"})

    job_title = "Print export"
    job_cancelled_message = "Print export cancelled: nothing was written"
    job_errors = (ExportError, _strata.Error, ValueError)
    job_thread_name = "strata-export"
    job_pass_events = True

    _browsed = False

    @classmethod
    def poll(cls, context):
        return context.scene is not None

    def invoke(self, context, event):
        """A folder browser (File > Export, the panel's Export button) that starts in the last
        export's folder; Quick Export and background runs export at once."""
        if self.quick or bpy.app.background:
            return super().invoke(context, event)
        if not self.directory:
            self.directory = browser_start_folder(context.scene)
        self._browsed = True
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def execute(self, context):
        if self._browsed:  # the browser's Export button: run on the worker thread (progress, Esc)
            self._browsed = False
            return super().invoke(context, None)
        return super().execute(context)

    def run_now(self, context):
        return self.job_done(context, run_export(context, self.directory, threads=self.threads))

    def job_call(self, context):
        return _strata.export_print, export_arguments(context, self.directory, threads=self.threads)

    def job_done(self, context, report):
        summary = summary_of(report)
        _last_summary[context.scene.name] = summary
        context.scene.strata.last_export_dir = summary["directory"]
        level = {"INFO"} if summary["watertight"] else {"WARNING"}
        self.report(level, f"Print export: {summary['text']} -> {summary['directory']}")
        return {"FINISHED"}


def browser_start_folder(scene):
    """Where the export's folder browser opens: the last export's folder, else the scene's Export
    Folder (when it can be resolved), else Blender's default (empty)."""
    if scene.strata.last_export_dir:
        return scene.strata.last_export_dir
    try:
        return export_directory(scene) + os.sep
    except ExportError:
        return ""


def preview_folder(scene, directory=""):
    """Where Preview Print looks: the given folder, else the last export's (wherever the browser
    sent it), else the scene's Export Folder."""
    if directory:
        return export_directory(scene, directory)
    if scene.strata.last_export_dir:
        return os.path.normpath(bpy.path.abspath(scene.strata.last_export_dir))
    return export_directory(scene)


def preview_collection_name(scene):
    return f"Print Preview ({scene.name})"


# what a preview changed, to give back on the second click: scene name -> {"layer_views": space
# pointers that had the layer view on, "shading": space pointer -> the shading type it had}. The
# sources it hid are listed on the preview collection itself (SOURCES_KEY), so they come back even
# after the file was saved and opened again.
_previews = {}
SOURCES_KEY = "strata_hidden_sources"


def preview_is_on(scene):
    return bpy.data.collections.get(preview_collection_name(scene)) is not None


def _view3d_spaces(context):
    for window in context.window_manager.windows:
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                yield area.spaces.active


def _start_preview(context, objects):
    """Shows the print as it will be printed: the imported ``objects`` in their collection, the
    layer view off, the layers and windows hidden, the 3D Views in Material Preview (texture and
    alpha); returns the collection."""
    from . import viewport

    scene = context.scene
    collection = bpy.data.collections.new(preview_collection_name(scene))
    scene.collection.children.link(collection)
    millimetre = 0.001 / max(scene.unit_settings.scale_length, 1e-12)
    for obj in objects:
        for users in list(obj.users_collection):
            users.objects.unlink(obj)
        collection.objects.link(obj)
        # the OBJ is in millimetres, in the scene's own axes
        obj.scale = (millimetre, millimetre, millimetre)
        obj.rotation_euler = (0.0, 0.0, 0.0)
        obj.location = (0.0, 0.0, 0.0)
        for slot in obj.material_slots:
            show_alpha(slot.material)
    state = _previews[scene.name] = {"layer_views": [], "shading": {}}
    for space in _view3d_spaces(context):
        if viewport.is_enabled(space):
            state["layer_views"].append(space.as_pointer())
            viewport.set_enabled(space, False, scene)
        if space.shading.type in {"SOLID", "WIREFRAME"}:
            state["shading"][space.as_pointer()] = space.shading.type
            space.shading.type = "MATERIAL"
    hidden = []
    for obj in bridge.layer_objects(scene) + bridge.window_objects(scene):
        if obj.visible_get():
            obj.hide_set(True)
            hidden.append(obj.name)
    collection[SOURCES_KEY] = hidden
    return collection


def _end_preview(context):
    """Gives back what _start_preview changed and removes the preview; returns the object count."""
    from . import viewport

    scene = context.scene
    collection = bpy.data.collections.get(preview_collection_name(scene))
    hidden = list(collection.get(SOURCES_KEY, ())) if collection is not None else []
    count = 0
    if collection is not None:
        for obj in list(collection.objects):
            bpy.data.objects.remove(obj)
            count += 1
        bpy.data.collections.remove(collection)
    for name in hidden:
        obj = scene.objects.get(name)
        if obj is not None:
            obj.hide_set(False)
    state = _previews.pop(scene.name, {"layer_views": [], "shading": {}})
    for space in _view3d_spaces(context):
        key = space.as_pointer()
        if key in state["shading"] and space.shading.type == "MATERIAL":
            space.shading.type = state["shading"][key]
        if key in state["layer_views"]:
            viewport.set_enabled(space, True, scene)
    return count


class STRATA_OT_preview_print(bpy.types.Operator):
    """Show the last exported print as it will be printed (the layer view off, the layers hidden,
    Material Preview); press again to go back"""

    bl_idname = "strata.preview_print"
    bl_label = "Preview Print"
    bl_options = {"REGISTER", "UNDO"}

    directory: StringProperty(name="Folder", description="Export folder to preview (empty: where the last "
                              "export went, else the scene's Export Folder)", default="", subtype="DIR_PATH")

    def execute(self, context):
        scene = context.scene
        if preview_is_on(scene):
            count = _end_preview(context)
            self.report({"INFO"}, f"Print preview closed ({count} printed layers removed)")
            return {"FINISHED"}
        try:
            folder = preview_folder(scene, self.directory)
        except ExportError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        path = os.path.join(folder, "artifact.obj")
        if not os.path.isfile(path):
            self.report({"ERROR"}, f"No exported OBJ at {path}: export first (with OBJ ticked)")
            return {"CANCELLED"}
        try:
            objects = import_obj(context, path)
        except RuntimeError as error:
            self.report({"ERROR"}, f"Could not load the preview: {error}")
            return {"CANCELLED"}
        collection = _start_preview(context, objects)
        self.report({"INFO"}, f"Previewing {len(objects)} printed layers in '{collection.name}': "
                              "press Preview Print again to go back")
        return {"FINISHED"}


def import_obj(context, path):
    """Blender's own OBJ importer (wm.obj_import in 3.3+/4.x, else the legacy add-on);
    returns the new objects. Forward/up axes are kept as in the file (Z up)."""
    before = set(bpy.data.objects)
    if hasattr(bpy.ops.wm, "obj_import"):
        bpy.ops.wm.obj_import(filepath=path, forward_axis="Y", up_axis="Z")
    else:
        bpy.ops.import_scene.obj(filepath=path, axis_forward="Y", axis_up="Z")
    return [o for o in bpy.data.objects if o not in before]


def show_alpha(material):
    """Make a preview material show its texture's alpha (the importer connects colour only)."""
    if material is None or not material.use_nodes:
        return
    tree = material.node_tree
    bsdf = next((n for n in tree.nodes if n.type == "BSDF_PRINCIPLED"), None)
    image = next((n for n in tree.nodes if n.type == "TEX_IMAGE"), None)
    if bsdf is None or image is None:
        return
    tree.links.new(image.outputs["Alpha"], bsdf.inputs["Alpha"])
    if hasattr(material, "blend_method"):
        # window texels are fully clear or opaque: alpha clip keeps the depth test between the
        # layers (blended objects do not write depth, so an outer layer would draw over a core)
        material.blend_method = "CLIP"
    if hasattr(material, "shadow_method"):
        material.shadow_method = "HASHED"


# --- UI


class STRATA_PT_export(StrataSubPanel, bpy.types.Panel):
    bl_label = "Print Export"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        scene = context.scene
        settings = scene.strata
        layout.prop(settings, "export_dir", text="Folder")
        layout.prop(settings, "inset", text="Inset")
        formats = layout.row(align=True)
        formats.use_property_split = False  # four toggles across the whole width, no label column
        for prop, _name in FORMATS:
            formats.prop(settings, prop, toggle=True)
        windows = bridge.window_objects(scene)
        if not windows:
            layout.label(text="Add a window first", icon="INFO")
        column = layout.column(align=True)
        # like File > Export: a folder browser; Quick Export writes into the Export Folder above at once
        column.operator(STRATA_OT_export_print.bl_idname, text="Export Print...", icon="EXPORT")
        column.operator(STRATA_OT_export_print.bl_idname, text="Quick Export", icon="FILE_FOLDER").quick = True
        previewing = preview_is_on(scene)
        layout.operator(STRATA_OT_preview_print.bl_idname, text="End Preview" if previewing else "Preview Print",
                        icon="HIDE_OFF", depress=previewing)
        summary = _last_summary.get(scene.name)
        if summary:
            box = layout.box()
            column = box.column(align=True)
            column.label(text=f"{summary['files']} files: {os.path.basename(summary['directory'])}",
                         icon="FILE_FOLDER")
            column.label(text=f"{summary['triangles_in']:,} \u2192 {summary['triangles_out']:,} tris")
            column.label(text=f"{summary['texels']:,} texels clear")
            column.label(text=f"UV conflicts: {summary['conflict_layers']}",
                         icon="ERROR" if summary["conflict_layers"] else "NONE")
            column.label(text=f"Watertight: {'yes' if summary['watertight'] else 'NO'}",
                         icon="CHECKMARK" if summary["watertight"] else "ERROR")
            for name in summary["skipped"]:
                column.label(text=f"'{name}' skipped inside", icon="INFO")


def menu_export(self, _context):
    self.layout.operator(STRATA_OT_export_print.bl_idname, text="Strata Transparent Print (.stl/.obj/.3mf)")


classes = (STRATA_OT_export_print, STRATA_OT_preview_print, STRATA_PT_export)


register, unregister = class_registration(classes, menu_entries=(("TOPBAR_MT_file_export", menu_export),))

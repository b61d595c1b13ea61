# SPDX-License-Identifier: GPL-3.0-or-later
"""Render Layer View: the native CPU renderer of the layer view into a Blender image.

``strata.render_layer_view`` renders the visible layers (evaluated, world-space meshes and
their Principled BSDF maps) from the scene camera, or from the 3D View it is run in, with the
scene's view settings (mode, shading, v_alpha) and each layer's highlight and tint, into the
image "Strata Layer View" (from the UI shown the way F12 shows a render), and optionally writes it to a PNG
or EXR. It needs no GPU, so it works in ``blender --background``. From the UI it runs on a
worker thread (progress bar, Esc cancels); from a script or in the background it runs
synchronously and a failure raises RuntimeError.

Command line (the add-on enabled in that Blender)::

    blender --background artifact.blend --python-exit-code 1 --python-expr \\
        "import bpy; bpy.ops.strata.render_layer_view(filepath='//layer_view.png')"

``render_figures`` renders the paper's Figure 1 / 2 / 3 configurations of the open scene into
a folder (the demo's renders).
"""

import os
import threading

import bpy
from bpy.props import BoolProperty, EnumProperty, IntProperty, StringProperty

from . import _strata, bridge, gather, jobs, measure_ops, section
from .registration import StrataSubPanel, class_registration

IMAGE_NAME = "Strata Layer View"
MAX_SIDE = 16384


class RenderError(Exception):
    """A problem with the scene that the user can fix; the message says what."""


# --- gathering (main thread)


def gather_layers(context, depsgraph):
    """The visible layer objects as _strata.render layer dicts, outermost first, read through the
    gatherer (gather.py: an unreadable image or RTI refuses the render, naming the layer), kept
    between renders until the depsgraph says they changed."""
    scene = context.scene
    objects = gather.visible_layers(scene)
    if not objects:
        raise RenderError("No visible layers: make layers from the selected meshes first (Make Layers)")
    try:
        layers, _notes = gather.render_layers(scene, depsgraph, objects, keep=True)
    except (gather.GatherError, ValueError) as error:
        raise RenderError(str(error)) from error
    return layers


def _view3d_region(context):
    """(region, region_3d) of the 3D View the operator runs in, or of the first one on screen."""
    if context.area is not None and context.area.type == "VIEW_3D" and context.region_data is not None:
        return context.region, context.region_data
    screen = context.screen
    for area in screen.areas if screen is not None else ():
        if area.type == "VIEW_3D":
            region = next((r for r in area.regions if r.type == "WINDOW"), None)
            if region is not None:
                return region, area.spaces.active.region_3d
    return None, None


def camera_matrices(context, depsgraph, use_camera, width, height):
    """(view, projection, width, height): row-major matrices and the image size (0: the scene's
    render resolution for a camera, the region's size for a 3D View)."""
    scene = context.scene
    if use_camera:
        camera = scene.camera
        if camera is None:
            raise RenderError("The scene has no active camera: add one, or render from the 3D View (use_camera=False)")
        if width <= 0 or height <= 0:
            percent = scene.render.resolution_percentage / 100.0
            width = width or max(1, int(scene.render.resolution_x * percent))
            height = height or max(1, int(scene.render.resolution_y * percent))
        projection = camera.calc_matrix_camera(depsgraph, x=width, y=height, scale_x=1.0, scale_y=1.0)
        view = camera.matrix_world.inverted()
    else:
        region, region_3d = _view3d_region(context)
        if region_3d is None:
            raise RenderError("No 3D View to render from (in the background, render the camera: use_camera=True)")
        width = width or region.width
        height = height or region.height
        view, projection = region_3d.view_matrix, region_3d.window_matrix
    if width > MAX_SIDE or height > MAX_SIDE:
        raise RenderError(f"{width} x {height} is too large: at most {MAX_SIDE} pixels a side")
    return bridge.matrix_rows(view), bridge.matrix_rows(projection), width, height


def render_arguments(context, *, use_camera=True, width=0, height=0, method="PER_LAYER", diagnostics=False,
                     threads=0):
    """Everything _strata.render needs for the scene as it is now (keyword arguments). ``threads``
    0: Blender's count, ``scene.render.threads`` (the command line's ``-t`` when given)."""
    depsgraph = context.evaluated_depsgraph_get()
    view, projection, width, height = camera_matrices(context, depsgraph, use_camera, width, height)
    settings = context.scene.strata
    return {
        "layers": gather_layers(context, depsgraph),
        "view_matrix": view,
        "projection_matrix": projection,
        "width": width,
        "height": height,
        "mode": settings.view_mode,
        "shading": measure_ops.native_shading(settings.shading),
        "v_alpha": float(settings.v_alpha),
        "path": method,
        "diagnostics": diagnostics,
        # the panel's Blend Opacity, as the GPU layer view uses it, so both show the same image
        "blend_opacity": float(settings.blend_opacity) if settings.view_mode == "ALPHA_BLEND" else None,
        "threads": int(threads or context.scene.render.threads),
        "section": section.view_plane(context),
    }


# --- results (main thread)


def store_image(result):
    """Writes the render into the image "Strata Layer View" (made or resized as needed); returns
    the image."""
    width, height = result["width"], result["height"]
    image = bpy.data.images.get(IMAGE_NAME)
    if image is None:
        image = bpy.data.images.new(IMAGE_NAME, width=width, height=height, alpha=True)
    elif tuple(image.size) != (width, height):
        image.scale(width, height)
    image.alpha_mode = "STRAIGHT"
    image.pixels.foreach_set(result["pixels"])
    image.update()
    return image


def _image_editors(context):
    return [area for window in context.window_manager.windows for area in window.screen.areas
            if area.type == "IMAGE_EDITOR"]


def show_image(context, image):
    """Shows ``image`` the way F12 shows its render: in an open Image Editor if there is one,
    otherwise where the Preferences' Render ▸ Display Mode says (a new window by default), through
    Blender's own render view; then returns the Image Editor areas that show it."""
    editors = _image_editors(context)
    if not editors and context.preferences.view.render_display_type != "NONE":
        bpy.ops.render.view_show("INVOKE_DEFAULT")  # opens an Image Editor with "Render Result"
        editors = _image_editors(context)
    for area in editors:
        area.spaces.active.image = image
        area.tag_redraw()
    return editors


def show_image_when_finished(window, image_name):
    """show_image() from a timer, once the operator has finished and its undo step is pushed:
    Blender's render view opens a window and moves the context into it, and an operator that
    finishes there gets no undo step of its own (Ctrl+Z after the render would also take back the
    step before it)."""
    pointer = window.as_pointer() if window is not None else 0

    def show():
        windows = bpy.context.window_manager.windows
        target = next((w for w in windows if w.as_pointer() == pointer), windows[0] if windows else None)
        image = bpy.data.images.get(image_name)
        if target is not None and image is not None:
            with bpy.context.temp_override(window=target, screen=target.screen):
                show_image(bpy.context, image)
        return None  # once

    bpy.app.timers.register(show, first_interval=0.0)


def image_path(filepath):
    """The absolute path a render is saved to (its folder made if needed); refuses a name that
    is not .png or .exr."""
    path = bpy.path.abspath(filepath)
    if os.path.splitext(path)[1].lower() not in (".png", ".exr"):
        raise RenderError(f"'{filepath}': the file name must end in .png or .exr")
    folder = os.path.dirname(path)
    if folder:
        try:
            os.makedirs(folder, exist_ok=True)
        except OSError as error:  # not writable, or a file in the way
            raise RenderError(f"cannot make the folder '{folder}' for '{filepath}': {error.strerror}") from None
    return path


def write_file(result, path):
    """Writes the render to ``path`` (.png or .exr), whole or not at all. Touches no Blender
    data: it runs on a writer thread (the native writer releases the GIL)."""
    # written under a temporary name (same extension: it picks the format) and renamed, so a
    # failure (a full disk, a killed farm job) never leaves a partial image under the real name
    stem, extension = os.path.splitext(path)
    temporary = f"{stem}.{os.getpid()}.{threading.get_ident()}.partial{extension}"
    try:
        _strata.write_render(temporary, result["pixels"], result["width"], result["height"])
        os.replace(temporary, path)
    except _strata.Error as error:  # its message names the file: the user's name, not ours
        raise RenderError(str(error).replace(temporary, path)) from None
    except OSError as error:
        raise RenderError(f"cannot write image '{path}': {error.strerror}") from None
    finally:
        if os.path.exists(temporary):
            os.remove(temporary)
    return path


class _Writer(threading.Thread):
    """write_file on its own thread, so the file is encoded while the main thread fills the
    Blender image (and never blocks the main thread alone)."""

    def __init__(self, result, path):
        super().__init__(name="strata-render-write", daemon=True)
        self.result, self.path, self.error = result, path, None

    def run(self):
        try:
            write_file(self.result, self.path)
        except RenderError as error:
            self.error = error


def store_and_save(result, context, filepath=""):
    """The render into the image "Strata Layer View" and, with ``filepath``, into that file (on a
    writer thread, at the same time); returns (image, path)."""
    measure_ops.add_legend(result, context.scene)  # before the file is written: it carries the legend too
    try:
        path = image_path(filepath) if filepath else None
    except RenderError:
        store_image(result)  # the render itself is kept
        raise
    writer = _Writer(result, path) if path else None
    if writer is not None:
        writer.start()
    try:
        image = store_image(result)
    finally:
        if writer is not None:
            writer.join()
    if writer is not None and writer.error is not None:
        raise writer.error
    return image, path


def render_to_image(context, *, filepath="", use_camera=True, width=0, height=0, method="PER_LAYER", threads=0):
    """The operator's work, synchronously: render, store in the image, save; returns (image, path)."""
    result = _strata.render(**render_arguments(context, use_camera=use_camera, width=width, height=height,
                                               method=method, threads=threads))
    return store_and_save(result, context, filepath)


# --- the operator


class STRATA_OT_render_layer_view(jobs.NativeJobOperator, bpy.types.Operator):
    """Render the layer view on the CPU (no GPU needed) into the image "Strata Layer View", optionally saved as PNG/EXR"""

    bl_idname = "strata.render_layer_view"
    bl_label = "Render Layer View"
    bl_options = {"REGISTER", "UNDO"}  # makes or overwrites the image "Strata Layer View"

    filepath: StringProperty(
        name="File",
        description="Also write the render to this .png or .exr file (empty: only the Blender image)",
        default="",
        subtype="FILE_PATH",
    )
    width: IntProperty(
        name="Width",
        description="Image width in pixels (0: the scene's render resolution, or the 3D View's width)",
        default=0,
        min=0,
        max=MAX_SIDE,
    )
    height: IntProperty(
        name="Height",
        description="Image height in pixels (0: the scene's render resolution, or the 3D View's height)",
        default=0,
        min=0,
        max=MAX_SIDE,
    )
    use_camera: BoolProperty(
        name="Use Camera",
        description="Render from the scene camera; off: from the point of view of the 3D View",
        default=True,
    )
    method: EnumProperty(
        name="Method",
        description="How fragments are collected; both give the same image",
        items=(
            ("PER_LAYER", "Per Layer", "One depth-tested pass per layer (fast)"),
            ("ABUFFER", "A-Buffer", "All fragments per pixel, sorted by depth (the paper's method, the reference)"),
        ),
        default="PER_LAYER",
    )
    threads: IntProperty(
        name="Threads",
        description="CPU threads of the render (0: Blender's count, from -t or the scene's render settings)",
        default=0,
        min=0,
        max=1024,
        options={"SKIP_SAVE"},
    )

    job_title = "Render Layer View"
    job_cancelled_message = "Render Layer View cancelled"
    job_errors = (RenderError, section.SectionError, _strata.Error, ValueError)
    job_thread_name = "strata-render"

    @classmethod
    def poll(cls, context):
        return context.scene is not None

    def _options(self):
        return {"use_camera": self.use_camera, "width": self.width, "height": self.height, "method": self.method,
                "threads": self.threads}

    def run_now(self, context):
        image, path = render_to_image(context, filepath=self.filepath, **self._options())
        return self._report_done(image, path)

    def job_call(self, context):
        return _strata.render, render_arguments(context, **self._options())

    def job_done(self, context, result):
        try:
            image, path = store_and_save(result, context, self.filepath)
        except self.job_errors as error:  # the file may not be writable
            return self.report_failure(error)
        show_image_when_finished(context.window, image.name)  # only from the UI (scripts use run_now)
        return self._report_done(image, path)

    def _report_done(self, image, path):
        where = f" and {path}" if path else ""
        self.report({"INFO"}, f"Rendered {image.size[0]} x {image.size[1]} into '{image.name}'{where}")
        return {"FINISHED"}


# --- the paper's figures (the demo)

# name, view mode, shading, highlighted layer indices (None: all), v_alpha, tint strength
FIGURES = (
    ("figure1a_geometry", "LAYERS", "GEOMETRY", (0,), 1.0, 0.0),
    ("figure1b_normal_map", "LAYERS", "NORMAL", (0,), 1.0, 0.0),
    ("figure1c_pbr", "LAYERS", "PBR", (0,), 1.0, 0.0),
    ("figure2a_outer_highlighted", "LAYERS", "PBR", (0,), 0.8, 0.5),
    ("figure2b_middle_highlighted", "LAYERS", "PBR", (1,), 0.8, 0.5),
    ("figure2c_all_highlighted", "LAYERS", "PBR", None, 0.8, 0.5),
    ("figure3_alpha_blending", "ALPHA_BLEND", "PBR", (), 0.5, 0.5),
)


def render_figures(context, directory, *, width=0, height=0):
    """Renders the open scene from its camera in the paper's Figure 1 (a/b/c: geometry, normal
    map, PBR of the outer layer), Figure 2 (outer / middle / all highlighted, tinted) and Figure 3
    (alpha blending) configurations into ``directory`` as PNGs; the scene's settings are restored
    afterwards. Returns the written paths."""
    scene = context.scene
    settings = scene.strata
    objects = bridge.layer_objects(scene)
    saved_scene = (settings.view_mode, settings.shading, settings.v_alpha)
    saved_layers = [(o.strata.highlight, o.strata.tint_strength) for o in objects]
    paths = []
    try:
        for name, mode, shading, highlighted, v_alpha, tint_strength in FIGURES:
            settings.view_mode, settings.shading, settings.v_alpha = mode, shading, v_alpha
            for index, obj in enumerate(objects):
                obj.strata.highlight = highlighted is None or index in highlighted
                obj.strata.tint_strength = tint_strength if index > 0 or mode == "ALPHA_BLEND" else 0.0
            _image, path = render_to_image(context, filepath=os.path.join(directory, name + ".png"), width=width,
                                           height=height)
            paths.append(path)
    finally:
        settings.view_mode, settings.shading, settings.v_alpha = saved_scene
        for obj, (highlight, tint_strength) in zip(objects, saved_layers):
            obj.strata.highlight, obj.strata.tint_strength = highlight, tint_strength
    return paths


# --- UI


class STRATA_PT_render(StrataSubPanel, bpy.types.Panel):
    bl_label = "Render"

    def draw(self, context):
        layout = self.layout
        column = layout.column(align=True)  # one above the other: side by side they are cut at the sidebar's width
        camera = column.operator(STRATA_OT_render_layer_view.bl_idname, text="Render Camera", icon="RENDER_STILL")
        camera.use_camera = True
        view = column.operator(STRATA_OT_render_layer_view.bl_idname, text="Render View", icon="RESTRICT_VIEW_OFF")
        view.use_camera = False
        if context.scene.camera is None:
            layout.label(text="No scene camera: Render View uses this 3D View", icon="INFO")
        layout.label(text="Opens in an Image Editor", icon="IMAGE_DATA")


classes = (STRATA_OT_render_layer_view, STRATA_PT_render)


register, unregister = class_registration(classes)

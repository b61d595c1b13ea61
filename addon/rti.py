# SPDX-License-Identifier: GPL-3.0-or-later
"""RTI (Reflectance Transformation Imaging) on a layer: import, derived maps, relighting.

``strata.import_rti`` reads a PTM, an HSH .rti or a relight folder (native readers), bakes the
RTI's surface normals (tangent-space normal map) and albedo (base colour) into the active layer's
UV space, by its UVs or by projection from a camera standing where the RTI camera stood, and
wires both into the layer's material, so the PBR layer view shows the RTI's relief.
``strata.rti_relight_preview`` relights the RTI for the panel's light direction and mode into an
image (shown in an open Image Editor).

Import also resamples the RTI's coefficients into the layer's UV space, as packed float images
"<layer> RTI Coefficients <i>" (Non-Color, three values per texel in RGB, alpha 1; saved inside
the .blend), so the layer view (GPU) and Render Layer View (CPU) relight the layer for the panel's
light and mode without reading the RTI file again: ``layer_input`` gives the renderer's 'rti' dict.
``strata.rti_drag_light`` sets the light by dragging on a hemisphere drawn over the 3D View.

The RTI path, mode, light and coefficient images live on the object in ``Object.strata_rti``.
"""

import math
import os

import bpy
from bpy.props import CollectionProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty, StringProperty
from bpy.types import Operator, Panel, PropertyGroup
from bpy_extras.io_utils import ImportHelper

from . import _strata, bridge
from .pure import materials, rti_light
from .registration import StrataSubPanel, class_registration, poll_failed

NO_LAYER_FOR_RTI = "Pick the layer to attach the RTI to (a row of the layer list)"
NO_RTI = "Pick a layer with an RTI (Import RTI first)"

NORMAL_NODE = "Strata RTI Normal"
ALBEDO_NODE = "Strata RTI Albedo"
NORMAL_MAP_NODE = "Strata RTI Normal Map"

MODES = (
    ("STANDARD", "Default", "The RTI's colour for the light direction"),
    ("SPECULAR", "Specular Enhancement", "Adds a highlight from the RTI normals, so fine relief catches the light"),
    ("DIFFUSE_GAIN", "Diffuse Gain", "Steepens how brightness follows the light, exaggerating the relief"),
    ("NORMALS", "Normals", "The surface normals in false colour"),
)
MAPPINGS = (
    ("UV", "By UVs", "The RTI image is the layer's texture space (its pixels cover UV 0..1)"),
    ("PROJECTION", "From Camera", "Project the RTI from a camera object standing where the RTI camera stood"),
)


light_from_angles = rti_light.light_from_angles


def light_from_object(light, frame_matrix, target):
    """Light direction in the frame of ``frame_matrix`` (the RTI camera, or the layer for UV
    mapping): a sun shines along its -Z axis, any other light from its position towards ``target``."""
    from mathutils import Vector

    if light.type == "LIGHT" and light.data.type == "SUN":
        world = light.matrix_world.to_3x3() @ Vector((0.0, 0.0, 1.0))
    else:
        world = light.matrix_world.translation - target
    local = frame_matrix.to_3x3().inverted_safe() @ world
    if local.length < 1e-12:
        return (0.0, 0.0, 1.0)
    local.normalize()
    return (local.x, local.y, max(0.0, local.z))


def _redraw(_self, context):
    """Property update: the layer view shows the new light or mode at once."""
    screen = getattr(context, "screen", None)
    for area in screen.areas if screen is not None else ():
        if area.type in {"VIEW_3D", "IMAGE_EDITOR"}:
            area.tag_redraw()


class StrataRtiPlane(PropertyGroup):
    image: PointerProperty(name="Coefficients", description="One packed float image of the RTI's coefficient maps",
                           type=bpy.types.Image)


class StrataRtiSettings(PropertyGroup):
    path: StringProperty(name="RTI", description="The RTI file or relight folder attached to this layer",
                         default="", subtype="FILE_PATH")
    format: StringProperty(name="Format", description="What kind of RTI was read", default="")
    mapping: EnumProperty(name="Mapping", description="How the RTI image maps onto the layer", items=MAPPINGS,
                          default="UV")
    camera: PointerProperty(name="RTI Camera", description="Camera standing where the RTI camera stood",
                            type=bpy.types.Object, poll=lambda _self, obj: obj.type == "CAMERA")
    mode: EnumProperty(name="Mode", description="How the RTI is shaded in the layer view, renders and the relight "
                       "preview", items=MODES, default="STANDARD", update=_redraw)
    light: PointerProperty(name="Light", description="A light object that sets the light direction (a sun shines "
                           "along its -Z axis, other lights from where they stand; empty: use azimuth and "
                           "elevation)", type=bpy.types.Object, poll=lambda _self, obj: obj.type == "LIGHT",
                           update=_redraw)
    azimuth: FloatProperty(name="Azimuth", description="Light direction around the image, from its right edge",
                           default=math.radians(45.0), min=-2 * math.pi, max=2 * math.pi, subtype="ANGLE",
                           update=_redraw)
    elevation: FloatProperty(name="Elevation", description="Light height above the image plane",
                             default=math.radians(45.0), min=0.0, max=math.pi / 2, subtype="ANGLE", update=_redraw)
    kd: FloatProperty(name="Diffuse", description="Specular enhancement: weight of the RTI colour",
                      default=0.6, min=0.0, max=2.0, update=_redraw)
    ks: FloatProperty(name="Specular", description="Specular enhancement: strength of the highlight",
                      default=0.5, min=0.0, max=2.0, update=_redraw)
    exponent: FloatProperty(name="Shininess", description="Specular enhancement: highlight exponent (higher is "
                            "tighter)", default=40.0, min=1.0, max=500.0, update=_redraw)
    gain: FloatProperty(name="Gain", description="Diffuse gain: how much the relief is exaggerated (1 = unchanged)",
                        default=4.0, min=0.0, max=50.0, update=_redraw)
    basis: StringProperty(name="Basis", description="The RTI's basis ('PTM' or 'HSH')", default="")
    color: StringProperty(name="Colour", description="The RTI's colour kind ('RGB', 'LRGB' or 'LUM')", default="")
    terms: IntProperty(name="Terms", description="Basis functions per colour function", default=0, min=0, max=9)
    coefficients: CollectionProperty(name="Coefficient Maps", description="The RTI's coefficients in the layer's "
                                     "UV space, packed float images (made by Import RTI)", type=StrataRtiPlane)


def _rti_frame(obj, settings):
    """The matrix whose frame the RTI's image axes are in, and the point lights aim at."""
    if settings.mapping == "PROJECTION" and settings.camera is not None:
        return settings.camera.matrix_world
    return obj.matrix_world


def light_direction(obj):
    """The current light direction of the object's RTI in the RTI image frame."""
    settings = obj.strata_rti
    if settings.light is not None:
        return light_from_object(settings.light, _rti_frame(obj, settings), obj.matrix_world.translation)
    return light_from_angles(settings.azimuth, settings.elevation)


def _image(name, width, height, pixels, color_space, alpha_mode=None):
    """A packed image with ``pixels`` (float32 RGBA, bottom row first); replaces one of that name."""
    old = bpy.data.images.get(name)
    if old is not None:
        bpy.data.images.remove(old)
    float_buffer = color_space == "Non-Color"
    image = bpy.data.images.new(name, width, height, alpha=True, float_buffer=float_buffer)
    materials.set_color_space(image, color_space)  # first: changing it later resets a generated image
    if alpha_mode is not None:
        image.alpha_mode = alpha_mode
    if float_buffer and hasattr(image, "use_half_precision"):
        image.use_half_precision = False
    image.pixels.foreach_set(pixels)
    image.file_format = "OPEN_EXR" if float_buffer else "PNG"
    try:
        image.pack()
    except RuntimeError:
        pass  # kept in memory only
    return image


def _new_material(obj):
    material = bpy.data.materials.new(f"{obj.name} Material")
    material.use_nodes = True
    return material


def _wire_material(obj, albedo, normal):
    """Base colour and normal map of every material of ``obj`` (one is made if it has none)."""
    for tree, principled in materials.editable_principled(obj, lambda: _new_material(obj)):
        x, y = principled.location.x, principled.location.y

        def node(name, kind, location):
            found = tree.nodes.get(name)
            if found is None:
                found = tree.nodes.new(kind)
                found.name = found.label = name
                found.location = location
            return found

        albedo_node = node(ALBEDO_NODE, "ShaderNodeTexImage", (x - 900, y))
        albedo_node.image = albedo
        tree.links.new(albedo_node.outputs["Color"], principled.inputs["Base Color"])
        normal_node = node(NORMAL_NODE, "ShaderNodeTexImage", (x - 900, y - 600))
        normal_node.image = normal
        normal_map = node(NORMAL_MAP_NODE, "ShaderNodeNormalMap", (x - 300, y - 600))
        tree.links.new(normal_node.outputs["Color"], normal_map.inputs["Color"])
        tree.links.new(normal_map.outputs["Normal"], principled.inputs["Normal"])


_cache = {}  # path -> (mtime, rti dict): relighting the same RTI again does not re-read it


def read_rti(path):
    """The RTI dict of ``path`` (cached while the file is unchanged)."""
    try:
        stamp = os.path.getmtime(path if not os.path.isdir(path) else os.path.join(path, "info.json"))
    except OSError:
        stamp = None
    cached = _cache.get(path)
    if cached is not None and cached[0] == stamp:
        return cached[1]
    rti = _strata.rti_read(path)
    _cache.clear()  # one RTI at a time: they are large
    _cache[path] = (stamp, rti)
    return rti


class RtiError(Exception):
    pass


def attach_rti(context, obj, path, mapping, camera, size):
    """Read the RTI, bake its maps into ``obj``'s UV space, wire them into its material.
    Returns (rti dict, bake result). Raises RtiError with a message for the user."""
    if obj is None or obj.type != "MESH":
        raise RtiError(NO_LAYER_FOR_RTI)
    if not obj.data.uv_layers:
        raise RtiError(f"'{obj.name}' has no UV map to bake the RTI into")
    try:
        rti = read_rti(path)
    except _strata.Error as error:
        raise RtiError(str(error)) from None
    depsgraph = context.evaluated_depsgraph_get()
    mesh = bridge.mesh_arrays(obj, depsgraph, uvs=True, normals=True, tangents=True)
    options = {"width": size, "height": size, "mapping": mapping}
    if mapping == "PROJECTION":
        if camera is None or camera.type != "CAMERA":
            raise RtiError("Projection needs a camera object standing where the RTI camera stood")
        projection = camera.calc_matrix_camera(depsgraph, x=rti["width"], y=rti["height"])
        options["view"] = bridge.matrix_rows(camera.matrix_world.inverted())
        options["projection"] = bridge.matrix_rows(projection)
    try:
        result = _strata.rti_bake(rti, mesh, coefficients=True, **options)
    except _strata.Error as error:
        raise RtiError(str(error)) from None
    base = os.path.basename(os.path.normpath(path))
    width, height = result["width"], result["height"]
    normal = _image(f"{obj.name} RTI Normal", width, height, result["normal_pixels"], "Non-Color")
    albedo = _image(f"{obj.name} RTI Albedo", width, height, result["albedo_pixels"], "sRGB")
    _wire_material(obj, albedo, normal)
    settings = obj.strata_rti
    for plane in settings.coefficients:  # the previous RTI's maps (it may have had more planes)
        if plane.image is not None:
            bpy.data.images.remove(plane.image)
    settings.coefficients.clear()
    for i, pixels in enumerate(result["coefficient_planes"]):
        plane = settings.coefficients.add()
        plane.image = _image(f"{obj.name} RTI Coefficients {i}", width, height, pixels, "Non-Color", "CHANNEL_PACKED")
    settings.basis, settings.color, settings.terms = rti["basis"], rti["color"], rti["terms"]
    settings.path = path
    settings.format = f"{rti['format']} {rti['width']} x {rti['height']} ({base})"
    settings.mapping = mapping
    if camera is not None:
        settings.camera = camera
    return rti, result


def has_coefficients(obj):
    """Whether the object carries an RTI's coefficient maps (the renderers then relight it)."""
    settings = getattr(obj, "strata_rti", None)
    return (settings is not None and settings.terms > 0 and len(settings.coefficients) > 0
            and all(p.image is not None for p in settings.coefficients))


def coefficient_plane_count(obj):
    return len(obj.strata_rti.coefficients)


def shading_parameters(obj):
    """The layer's RTI light (RTI frame) and mode parameters, as the renderers take them."""
    settings = obj.strata_rti
    return {"light": tuple(light_direction(obj)), "mode": settings.mode, "kd": float(settings.kd),
            "ks": float(settings.ks), "exponent": float(settings.exponent), "gain": float(settings.gain)}


def layer_input(obj, cache=None):
    """The 'rti' entry of ``obj``'s _strata.render layer dict (coefficient planes read from the
    packed images, the current light and mode), or None when the layer has no RTI maps.
    ``cache`` (a dict) keeps read pixels between calls of one render."""
    if not has_coefficients(obj):
        return None
    settings = obj.strata_rti
    cache = {} if cache is None else cache
    planes = []
    for plane in settings.coefficients:
        key = plane.image.name
        if key not in cache:
            try:
                cache[key] = materials.image_pixels(plane.image)
            except ValueError as error:
                raise RtiError(f"'{obj.name}': {error}") from None
        planes.append(cache[key])
    width, height = planes[0][1], planes[0][2]
    if any(p[1:] != (width, height) for p in planes):
        raise RtiError(f"'{obj.name}': its RTI coefficient images differ in size (Import RTI again)")
    entry = {"planes": [p[0] for p in planes], "width": width, "height": height, "basis": settings.basis,
             "color": settings.color, "terms": int(settings.terms)}
    entry.update(shading_parameters(obj))
    return entry


def relight_preview(obj):
    """Relight the object's RTI for its light and mode into the image '<obj> RTI Relit'."""
    settings = obj.strata_rti
    if not settings.path:
        raise RtiError(f"'{obj.name}' has no RTI attached (Import RTI first)")
    try:
        rti = read_rti(bpy.path.abspath(settings.path))
        result = _strata.rti_relight(rti, light=light_direction(obj), mode=settings.mode, kd=settings.kd,
                                     ks=settings.ks, exponent=settings.exponent, gain=settings.gain)
    except _strata.Error as error:
        raise RtiError(str(error)) from None
    image = _image(f"{obj.name} RTI Relit", result["width"], result["height"], result["pixels"], "sRGB")
    for window in getattr(bpy.context.window_manager, "windows", []):
        for area in window.screen.areas:
            if area.type == "IMAGE_EDITOR":
                area.spaces.active.image = image
                area.tag_redraw()
    return image


class STRATA_OT_import_rti(Operator, ImportHelper):
    """Attach an RTI (PTM, HSH .rti or relight folder) to the active layer: its normals become the
    layer's normal map and its albedo the base colour, so the layer view shows the RTI's relief"""

    bl_idname = "strata.import_rti"
    bl_label = "Import RTI"
    bl_options = {"REGISTER", "UNDO"}

    filter_glob: StringProperty(default="*.ptm;*.rti;*.hsh;info.json", options={"HIDDEN"})
    filepath: StringProperty(name="RTI", description="A .ptm, an HSH .rti, or a relight folder's info.json",
                             default="", subtype="FILE_PATH")
    mapping: EnumProperty(name="Mapping", description="How the RTI image maps onto the layer", items=MAPPINGS,
                          default="UV")
    camera: StringProperty(name="Camera", description="Projection: the camera object standing where the RTI "
                           "camera stood (empty: the scene camera)", default="")
    size: IntProperty(name="Map Size", description="Width and height of the baked maps in pixels", default=1024,
                      min=16, max=16384)

    @classmethod
    def poll(cls, context):
        # checked before the file browser opens: the user learns first that a layer is needed
        obj = context.active_object
        return (obj is not None and obj.type == "MESH") or poll_failed(cls, NO_LAYER_FOR_RTI)

    def execute(self, context):
        path = bpy.path.abspath(self.filepath)
        camera = None
        if self.mapping == "PROJECTION":
            camera = bpy.data.objects.get(self.camera) if self.camera else context.scene.camera
        try:
            rti, result = attach_rti(context, context.active_object, path, self.mapping, camera, self.size)
        except RtiError as error:
            self.report({"ERROR"}, f"RTI '{os.path.basename(os.path.normpath(path))}': {error}")
            return {"CANCELLED"}
        share = 100.0 * result["texels_covered"] / max(1, result["texels_in_uv"])
        self.report({"INFO"}, f"RTI {rti['format']} ({rti['width']} x {rti['height']}) baked into "
                              f"'{context.active_object.name}': {share:.0f}% of its UV area")
        return {"FINISHED"}


class STRATA_OT_rti_relight_preview(Operator):
    """Relight the active layer's RTI for the panel's light and mode into an image (shown in an open
    Image Editor)"""

    bl_idname = "strata.rti_relight_preview"
    bl_label = "Relight Preview"
    bl_options = {"REGISTER", "UNDO"}  # makes or overwrites the image "<layer> RTI Relit"

    def execute(self, context):
        obj = context.active_object
        if obj is None:
            self.report({"ERROR"}, NO_RTI)
            return {"CANCELLED"}
        try:
            image = relight_preview(obj)
        except RtiError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self.report({"INFO"}, f"Relit '{image.name}'")
        return {"FINISHED"}


def _widget_geometry(region):
    """Centre (x, y) and radius in region pixels of the hemisphere widget."""
    radius = max(40.0, 0.3 * min(region.width, region.height))
    return region.width * 0.5, region.height * 0.5, radius


def _uniform_color_shader(gpu):
    try:
        return gpu.shader.from_builtin("UNIFORM_COLOR")
    except ValueError:  # Blender before 3.4 spelled it with the 2D_ prefix
        return gpu.shader.from_builtin("2D_UNIFORM_COLOR")


def _draw_widget(operator):
    """POST_PIXEL draw handler: the hemisphere (seen from above), the light dot and the readout."""
    context = bpy.context
    if context.region is None or context.region.as_pointer() != operator.region_pointer:
        return
    import blf
    import gpu
    from gpu_extras.batch import batch_for_shader

    cx, cy, radius = _widget_geometry(context.region)
    settings = operator.settings()
    if settings is None:
        return
    shader = _uniform_color_shader(gpu)
    gpu.state.blend_set("ALPHA")
    steps = 64
    ring = [(cx + radius * math.cos(2 * math.pi * i / steps), cy + radius * math.sin(2 * math.pi * i / steps))
            for i in range(steps + 1)]
    disc = [(cx, cy)] + ring
    fan = [(0, i, i + 1) for i in range(1, steps + 1)]
    shader.bind()
    shader.uniform_float("color", (0.05, 0.05, 0.05, 0.35))
    batch_for_shader(shader, "TRIS", {"pos": disc}, indices=fan).draw(shader)
    shader.uniform_float("color", (0.9, 0.9, 0.9, 0.9))
    batch_for_shader(shader, "LINE_STRIP", {"pos": ring}).draw(shader)
    half = [(cx + 0.5 * radius * math.cos(2 * math.pi * i / steps), cy + 0.5 * radius * math.sin(2 * math.pi * i / steps))
            for i in range(steps + 1)]  # elevation 60 degrees
    shader.uniform_float("color", (0.9, 0.9, 0.9, 0.35))
    batch_for_shader(shader, "LINE_STRIP", {"pos": half}).draw(shader)
    batch_for_shader(shader, "LINES", {"pos": [(cx - radius, cy), (cx + radius, cy), (cx, cy - radius),
                                               (cx, cy + radius)]}).draw(shader)
    x, y = rti_light.angles_to_widget(settings.azimuth, settings.elevation)
    px, py, dot = cx + x * radius, cy + y * radius, 7.0
    square = [(px - dot, py - dot), (px + dot, py - dot), (px + dot, py + dot), (px - dot, py + dot)]
    shader.uniform_float("color", (1.0, 0.85, 0.2, 1.0))
    batch_for_shader(shader, "TRIS", {"pos": square}, indices=((0, 1, 2), (0, 2, 3))).draw(shader)
    gpu.state.blend_set("NONE")
    font = 0
    blf.color(font, 1.0, 1.0, 1.0, 1.0)
    if bpy.app.version >= (4, 0, 0):
        blf.size(font, 14)
    else:
        blf.size(font, 14, 72)
    blf.position(font, cx - radius, cy - radius - 22, 0)
    blf.draw(font, rti_light.readout(settings.azimuth, settings.elevation))
    blf.position(font, cx - radius, cy - radius - 40, 0)
    blf.draw(font, "Drag: light direction   Click / Enter: confirm   Esc / right-click: cancel")


class STRATA_OT_rti_drag_light(Operator):
    """Set the RTI light by dragging on a hemisphere drawn over the 3D View (the centre is straight
    above, the rim the horizon); the layer view relights live. Click or Enter confirms, Esc or
    right-click restores the previous light"""

    bl_idname = "strata.rti_drag_light"
    bl_label = "Drag Light"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        if context.area is None or context.area.type != "VIEW_3D":
            return poll_failed(cls, "Drag Light works in a 3D View")
        return (obj is not None and hasattr(obj, "strata_rti") and bool(obj.strata_rti.path)) or poll_failed(cls, NO_RTI)

    def settings(self):
        obj = bpy.data.objects.get(self.object_name)
        return obj.strata_rti if obj is not None else None

    def invoke(self, context, event):
        region = next((r for r in context.area.regions if r.type == "WINDOW"), None)
        if region is None:
            self.report({"ERROR"}, "Drag Light needs a 3D View")
            return {"CANCELLED"}
        obj = context.active_object
        settings = obj.strata_rti
        self.object_name = obj.name
        self.region_pointer = region.as_pointer()
        self.region = region
        self.saved = (settings.light, settings.azimuth, settings.elevation)
        if settings.light is not None:  # start where the light object shines from, then drag by angles
            settings.azimuth, settings.elevation = rti_light.angles_from_light(light_direction(obj))
            settings.light = None
        self.handle = bpy.types.SpaceView3D.draw_handler_add(_draw_widget, (self,), "WINDOW", "POST_PIXEL")
        self.dragging = False
        context.window_manager.modal_handler_add(self)
        context.area.tag_redraw()
        return {"RUNNING_MODAL"}

    def _apply(self, context, event):
        cx, cy, radius = _widget_geometry(self.region)
        x = (event.mouse_x - self.region.x - cx) / radius
        y = (event.mouse_y - self.region.y - cy) / radius
        settings = self.settings()
        if settings is not None:
            settings.azimuth, settings.elevation = rti_light.widget_to_angles(x, y)
        context.area.tag_redraw()

    def _finish(self, context):
        if self.handle is not None:
            bpy.types.SpaceView3D.draw_handler_remove(self.handle, "WINDOW")
            self.handle = None
        if context.area is not None:
            context.area.tag_redraw()

    def modal(self, context, event):
        if event.type in {"ESC", "RIGHTMOUSE"} and event.value == "PRESS":
            settings = self.settings()
            if settings is not None:
                settings.light, settings.azimuth, settings.elevation = self.saved
            self._finish(context)
            return {"CANCELLED"}
        if event.type in {"RET", "NUMPAD_ENTER"} and event.value == "PRESS":
            self._finish(context)
            return {"FINISHED"}
        if event.type == "LEFTMOUSE":
            if event.value == "PRESS":
                self.dragging = True
                self._apply(context, event)
            elif event.value == "RELEASE" and self.dragging:
                self._apply(context, event)
                self._finish(context)
                return {"FINISHED"}
            return {"RUNNING_MODAL"}
        if event.type == "MOUSEMOVE":
            self._apply(context, event)  # live: the light follows the mouse, a click confirms
            return {"RUNNING_MODAL"}
        return {"RUNNING_MODAL"} if event.type.startswith(("MOUSE", "TRACKPAD")) else {"PASS_THROUGH"}


class STRATA_PT_rti(StrataSubPanel, Panel):
    bl_label = "RTI"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        obj = context.active_object
        layout.operator(STRATA_OT_import_rti.bl_idname, icon="IMAGE_RGB")
        if obj is None or obj.type != "MESH" or not obj.strata_rti.path:
            return
        settings = obj.strata_rti
        layout.label(text=settings.format or os.path.basename(settings.path), icon="FILE_IMAGE")
        layout.prop(settings, "mode")
        layout.prop(settings, "light")
        if settings.light is None:
            column = layout.column(align=True)
            column.prop(settings, "azimuth")
            column.prop(settings, "elevation")
        layout.operator(STRATA_OT_rti_drag_light.bl_idname, icon="LIGHT_HEMI")
        if not has_coefficients(obj):
            layout.label(text="Import again to relight in the layer view", icon="INFO")
        if settings.mode == "SPECULAR":
            column = layout.column(align=True)
            column.prop(settings, "kd")
            column.prop(settings, "ks")
            column.prop(settings, "exponent")
        elif settings.mode == "DIFFUSE_GAIN":
            layout.prop(settings, "gain")
        layout.operator(STRATA_OT_rti_relight_preview.bl_idname, icon="LIGHT_SUN")


classes = (StrataRtiPlane, StrataRtiSettings, STRATA_OT_import_rti, STRATA_OT_rti_relight_preview,
           STRATA_OT_rti_drag_light, STRATA_PT_rti)


def _menu_import(self, _context):
    self.layout.operator(STRATA_OT_import_rti.bl_idname, text="Strata RTI (.ptm/.rti/info.json)")


_register_classes, _unregister_classes = class_registration(classes, menu_entries=(("TOPBAR_MT_file_import",
                                                                                   _menu_import),))


def register():
    _register_classes()
    bpy.types.Object.strata_rti = PointerProperty(type=StrataRtiSettings)


def unregister():
    del bpy.types.Object.strata_rti
    _unregister_classes()
    _cache.clear()

# SPDX-License-Identifier: GPL-3.0-or-later
"""RTI (Reflectance Transformation Imaging) on a layer: import, derived maps, relighting.

``strata.import_rti`` reads a PTM, an HSH .rti or a relight folder (native readers), bakes the
RTI's surface normals (tangent-space normal map) and albedo (base colour) into the active layer's
UV space, by its UVs or by projection from a camera standing where the RTI camera stood, and
wires both into the layer's material, so the PBR layer view shows the RTI's relief.
``strata.rti_relight_preview`` relights the RTI for the panel's light direction and mode into an
image (shown in an open Image Editor).

The RTI path, mode and light live on the object in ``Object.strata_rti``.
"""

import math
import os

import bpy
from bpy.props import EnumProperty, FloatProperty, IntProperty, PointerProperty, StringProperty
from bpy.types import Operator, Panel, PropertyGroup
from bpy_extras.io_utils import ImportHelper

from . import _strata, bridge, materials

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


def light_from_angles(azimuth, elevation):
    """Unit light direction in the RTI image frame (+x right, +y up, +z towards the camera) from
    an azimuth (radians, counter-clockwise from +x) and an elevation above the image plane."""
    c = math.cos(elevation)
    return (c * math.cos(azimuth), c * math.sin(azimuth), math.sin(elevation))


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


class StrataRtiSettings(PropertyGroup):
    path: StringProperty(name="RTI", description="The RTI file or relight folder attached to this layer",
                         default="", subtype="FILE_PATH")
    format: StringProperty(name="Format", description="What kind of RTI was read", default="")
    mapping: EnumProperty(name="Mapping", description="How the RTI image maps onto the layer", items=MAPPINGS,
                          default="UV")
    camera: PointerProperty(name="RTI Camera", description="Camera standing where the RTI camera stood",
                            type=bpy.types.Object, poll=lambda _self, obj: obj.type == "CAMERA")
    mode: EnumProperty(name="Mode", description="How the RTI is shaded in the relight preview", items=MODES,
                       default="STANDARD")
    light: PointerProperty(name="Light", description="A light object that sets the light direction "
                           "(empty: use azimuth and elevation)", type=bpy.types.Object,
                           poll=lambda _self, obj: obj.type == "LIGHT")
    azimuth: FloatProperty(name="Azimuth", description="Light direction around the image, from its right edge",
                           default=math.radians(45.0), min=-2 * math.pi, max=2 * math.pi, subtype="ANGLE")
    elevation: FloatProperty(name="Elevation", description="Light height above the image plane",
                             default=math.radians(45.0), min=0.0, max=math.pi / 2, subtype="ANGLE")
    kd: FloatProperty(name="Diffuse", description="Specular enhancement: weight of the RTI colour",
                      default=0.6, min=0.0, max=2.0)
    ks: FloatProperty(name="Specular", description="Specular enhancement: strength of the highlight",
                      default=0.5, min=0.0, max=2.0)
    exponent: FloatProperty(name="Shininess", description="Specular enhancement: highlight exponent (higher is "
                            "tighter)", default=40.0, min=1.0, max=500.0)
    gain: FloatProperty(name="Gain", description="Diffuse gain: how much the relief is exaggerated (1 = unchanged)",
                        default=4.0, min=0.0, max=50.0)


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


def _set_color_space(image, name):
    available = image.colorspace_settings.bl_rna.properties["name"].enum_items.keys()
    if name in available:
        image.colorspace_settings.name = name


def _image(name, width, height, pixels, color_space):
    """A packed image with ``pixels`` (float32 RGBA, bottom row first); replaces one of that name."""
    old = bpy.data.images.get(name)
    if old is not None:
        bpy.data.images.remove(old)
    float_buffer = color_space == "Non-Color"
    image = bpy.data.images.new(name, width, height, alpha=True, float_buffer=float_buffer)
    _set_color_space(image, color_space)  # first: changing it later resets a generated image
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
        raise RtiError("Select the layer mesh to attach the RTI to")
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
        result = _strata.rti_bake(rti, mesh, **options)
    except _strata.Error as error:
        raise RtiError(str(error)) from None
    base = os.path.basename(os.path.normpath(path))
    normal = _image(f"{obj.name} RTI Normal", result["width"], result["height"], result["normal_pixels"], "Non-Color")
    albedo = _image(f"{obj.name} RTI Albedo", result["width"], result["height"], result["albedo_pixels"], "sRGB")
    _wire_material(obj, albedo, normal)
    settings = obj.strata_rti
    settings.path = path
    settings.format = f"{rti['format']} {rti['width']} x {rti['height']} ({base})"
    settings.mapping = mapping
    if camera is not None:
        settings.camera = camera
    return rti, result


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
    bl_options = {"REGISTER"}

    def execute(self, context):
        obj = context.active_object
        if obj is None:
            self.report({"ERROR"}, "Select a layer with an RTI")
            return {"CANCELLED"}
        try:
            image = relight_preview(obj)
        except RtiError as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self.report({"INFO"}, f"Relit '{image.name}'")
        return {"FINISHED"}


class STRATA_PT_rti(Panel):
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Strata"
    bl_label = "RTI"
    bl_parent_id = "STRATA_PT_main"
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
        if settings.mode == "SPECULAR":
            column = layout.column(align=True)
            column.prop(settings, "kd")
            column.prop(settings, "ks")
            column.prop(settings, "exponent")
        elif settings.mode == "DIFFUSE_GAIN":
            layout.prop(settings, "gain")
        layout.operator(STRATA_OT_rti_relight_preview.bl_idname, icon="LIGHT_SUN")


classes = (StrataRtiSettings, STRATA_OT_import_rti, STRATA_OT_rti_relight_preview, STRATA_PT_rti)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Object.strata_rti = PointerProperty(type=StrataRtiSettings)


def unregister():
    del bpy.types.Object.strata_rti
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
    _cache.clear()

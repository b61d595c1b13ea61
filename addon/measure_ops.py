# SPDX-License-Identifier: GPL-3.0-or-later
"""Measuring the strata in Blender: the operators, the attributes they store, the Measure panel,
the MEASURE shading's inputs for both renderers, and the legend in the 3D View.

- ``strata.measure_thickness`` measures every visible layer but the innermost against the next
  inner one: per vertex ``strata_thickness`` (closest distance) and ``strata_thickness_normal``
  (along the inward normal; NaN where the ray hits nothing).
- ``strata.measure_change`` measures the active mesh against the other selected one, the
  reference: per vertex ``strata_change``, the signed distance (negative inside: lost material).

Both measure the evaluated meshes (modifiers, shape keys and epochs applied), compute every pair
before writing anything (a failure leaves the scene as it was), keep the stats on the scene for
the panel and the automatic colour range, and with ``filepath`` write the JSON report (mm) and a
histogram PNG per pair beside it. The numbers and pictures are made in ``measure`` (no bpy).

The MEASURE shading gives each layer a colour-map image as base colour and per-corner map
coordinates (``_strata.measure_map_uvs``) as UVs, so the GPU layer view and the CPU renderer
colour it through the texture path they already share and agree as they do for any texture.
"""

import json
import math
import os
from array import array

import bpy
from bpy.props import StringProperty

from . import _strata, bridge
from .pure import materials, measure
from .registration import StrataSubPanel, class_registration

STATS_KEY = "strata_measure"  # scene custom property: JSON of the last stats per measure


class MeasureError(Exception):
    """A problem with the scene that the user can fix; the message says what."""


def unit_scale_mm(scene):
    """Millimetres per scene unit, as the print export converts."""
    return float(scene.unit_settings.scale_length) * 1000.0


# --- gathering and storing


def _mesh_of(obj, depsgraph, role):
    """The evaluated world-space mesh dict of a mesh object that can hold per-vertex values."""
    if obj.type != "MESH":
        raise MeasureError(f"'{obj.name}' is not a mesh (its type is {obj.type}): {role} must be a mesh")
    evaluated = len(obj.evaluated_get(depsgraph).data.vertices)
    if evaluated != len(obj.data.vertices):
        raise MeasureError(f"'{obj.name}': its modifiers change the vertex count ({len(obj.data.vertices)} -> "
                           f"{evaluated}), so per-vertex values cannot be stored on its mesh; apply them first")
    if evaluated == 0:
        raise MeasureError(f"'{obj.name}' is empty: it has no vertices to measure")
    return bridge.mesh_arrays(obj, depsgraph, uvs=False, normals=False)


def store_attribute(mesh, name, values, notes):
    """Writes one float per vertex into the point attribute ``name``; an attribute of that name
    with another type or domain is replaced (and a note says so)."""
    attribute = mesh.attributes.get(name)
    if attribute is not None and (attribute.data_type != "FLOAT" or attribute.domain != "POINT"):
        notes.append(f"'{mesh.name}': the attribute '{name}' ({attribute.data_type.lower()} on "
                     f"{attribute.domain.lower()}) was replaced by a float point attribute")
        mesh.attributes.remove(attribute)
        attribute = None
    if attribute is None:
        attribute = mesh.attributes.new(name, "FLOAT", "POINT")
    attribute.data.foreach_set("value", values)
    mesh.update()


def stored_stats(scene):
    """The last stats per measure kind: {kind: {"pairs": [...]}} (scene units)."""
    try:
        return json.loads(scene.get(STATS_KEY, "{}"))
    except (TypeError, ValueError):
        return {}


def _keep_stats(scene, kind, pairs):
    data = stored_stats(scene)
    data[kind] = {"pairs": [{"layer": p["layer"], "reference": p["reference"], "stats": p["stats"]} for p in pairs]}
    scene[STATS_KEY] = json.dumps(data, allow_nan=True)


def main_stats(pair):
    """The stats that a pair's colour and histogram show (closest thickness, or change)."""
    return pair["stats"].get("strata_thickness") or pair["stats"].get("strata_change")


def value_range(scene):
    """(lo, hi) in scene units of the MEASURE colours: automatic from the stored stats of the
    shown measure, or the user's range."""
    settings = scene.strata
    if not settings.measure_range_auto:
        lo, hi = settings.measure_range
        return (lo, hi) if hi > lo else (lo, lo + 1e-6)
    pairs = stored_stats(scene).get(settings.measure, {}).get("pairs", [])
    return measure.auto_range([main_stats(p) for p in pairs], settings.measure)


def _write_files(filepath, kind, pairs, scene, values):
    """The JSON report and a histogram PNG per pair beside it; returns the paths written."""
    path = bpy.path.abspath(filepath)
    if not path.lower().endswith(".json"):
        raise MeasureError(f"'{filepath}': the report's file name must end in .json")
    scale = unit_scale_mm(scene)
    lo, hi = measure.auto_range([main_stats(p) for p in pairs], kind)
    written = []
    try:
        measure.write_report(path, measure.report(kind, pairs, scale))
        written.append(path)
        for index, (pair, pair_values) in enumerate(zip(pairs, values)):
            png = measure.histogram_path(path, index, pair)
            measure.write_atomically(png, measure.histogram_png([v * scale for v in pair_values], kind,
                                                                (lo * scale, hi * scale)))
            written.append(png)
    except OSError as error:
        raise MeasureError(f"cannot write '{error.filename or filepath}': {error.strerror}") from None
    return written


# --- the two measures


def measure_thickness(context, filepath=""):
    """Measures every visible layer against the next inner one; returns (pairs, messages)."""
    from . import viewport

    scene = context.scene
    depsgraph = context.evaluated_depsgraph_get()
    objects = viewport.visible_layers(scene)
    if not objects:
        raise MeasureError("No visible layers: make layers from the selected meshes first (Make Layers)")
    messages = [f"layer '{objects[-1].name}' has no inner layer to measure against: skipped"]
    if len(objects) < 2:
        raise MeasureError(messages[0] + "; thickness needs at least two visible layers")
    meshes = [_mesh_of(o, depsgraph, "a layer") for o in objects]
    # all pairs in one call: their trees are built side by side over the worker pool
    results = _strata.measure_thickness_pairs([
        {"mesh": mesh, "inner": inner_mesh, "mesh_name": f"layer '{outer.name}'", "inner_name": f"layer '{inner.name}'"}
        for outer, inner, mesh, inner_mesh in zip(objects, objects[1:], meshes, meshes[1:])])
    pairs, values = [], []
    for outer, inner, result in zip(objects, objects[1:], results):
        pairs.append({"object": outer, "layer": outer.name, "reference": inner.name,
                      "closest": result["closest"], "along_normal": result["along_normal"],
                      "stats": {"strata_thickness": measure.statistics(result["closest"]),
                                "strata_thickness_normal": measure.statistics(result["along_normal"])}})
        values.append(result["closest"])
    written = _write_files(filepath, "THICKNESS", pairs, scene, values) if filepath else []
    # everything measured (and the files written): now the scene changes
    for pair in pairs:
        store_attribute(pair["object"].data, measure.ATTRIBUTES["THICKNESS"], pair["closest"], messages)
        store_attribute(pair["object"].data, measure.NORMAL_ATTRIBUTE, pair["along_normal"], messages)
    _keep_stats(scene, "THICKNESS", pairs)
    scene.strata.measure = "THICKNESS"
    return pairs, messages, written


def measure_change(context, filepath=""):
    """Measures the active mesh against the other selected object; returns (pairs, messages)."""
    scene = context.scene
    active = context.active_object
    if active is None:
        raise MeasureError("No active object: select the reference, then the mesh to measure (active)")
    others = [o for o in context.selected_objects if o != active]
    if len(others) != 1:
        raise MeasureError(f"Select exactly one reference besides the active mesh '{active.name}' "
                           f"({len(others)} other objects are selected)")
    reference = others[0]
    depsgraph = context.evaluated_depsgraph_get()
    mesh = _mesh_of(active, depsgraph, "the measured object")
    if reference.type != "MESH":
        raise MeasureError(f"the reference '{reference.name}' is not a mesh (its type is {reference.type})")
    reference_mesh = bridge.mesh_arrays(reference, depsgraph, uvs=False, normals=False)
    distances = _strata.measure_change(mesh, reference_mesh, mesh_name=f"'{active.name}'",
                                       reference_name=f"the reference '{reference.name}'")
    pairs = [{"object": active, "layer": active.name, "reference": reference.name,
              "stats": {"strata_change": measure.statistics(distances)}}]
    written = _write_files(filepath, "CHANGE", pairs, scene, [distances]) if filepath else []
    messages = []
    store_attribute(active.data, measure.ATTRIBUTES["CHANGE"], distances, messages)
    _keep_stats(scene, "CHANGE", pairs)
    scene.strata.measure = "CHANGE"
    return pairs, messages, written


def summary(pair, scene):
    """One line of a pair's stats in mm, for reports and the panel."""
    s = measure.statistics([]) if main_stats(pair) is None else main_stats(pair)
    scale = unit_scale_mm(scene)
    text = (f"{pair['layer']} -> {pair['reference']}: median {measure.format_value(s['median'] * scale)} mm "
            f"(5% {measure.format_value(s['p5'] * scale)}, 95% {measure.format_value(s['p95'] * scale)})")
    normal = pair["stats"].get(measure.NORMAL_ATTRIBUTE)
    if normal is not None and normal["no_hit"]:
        text += f", {normal['no_hit']} normal rays without a hit"
    return text


class _MeasureOperator:
    bl_options = {"REGISTER", "UNDO"}

    filepath: StringProperty(
        name="Report",
        description="Also write the stats as JSON (millimetres) and a histogram PNG per pair beside it (empty: none)",
        default="",
        subtype="FILE_PATH",
    )

    def execute(self, context):
        try:
            pairs, messages, written = self.measure(context, self.filepath)
        except (MeasureError, _strata.Error) as error:
            self.report({"ERROR"}, f"{self.bl_label} failed: {error}")
            return {"CANCELLED"}
        for message in messages:
            self.report({"WARNING"} if "replaced" in message else {"INFO"}, message)
        where = f"; wrote {len(written)} files beside {written[0]}" if written else ""
        self.report({"INFO"}, "; ".join(summary(p, context.scene) for p in pairs) + where)
        return {"FINISHED"}


class STRATA_OT_measure_thickness(_MeasureOperator, bpy.types.Operator):
    """Measure each visible layer's thickness over the next inner one (attributes strata_thickness, strata_thickness_normal)"""

    bl_idname = "strata.measure_thickness"
    bl_label = "Measure Thickness"

    @classmethod
    def poll(cls, context):
        return context.scene is not None

    def measure(self, context, filepath):
        return measure_thickness(context, filepath)


class STRATA_OT_measure_change(_MeasureOperator, bpy.types.Operator):
    """Measure the active mesh's signed distance to the other selected mesh, the reference (attribute strata_change; negative: lost material)"""

    bl_idname = "strata.measure_change"
    bl_label = "Measure Change"

    @classmethod
    def poll(cls, context):
        if context.active_object is None or len(context.selected_objects) != 2:
            cls.poll_message_set("Select the reference mesh, then the mesh to measure (active)") if hasattr(
                cls, "poll_message_set") else None
            return False
        return True

    def measure(self, context, filepath):
        return measure_change(context, filepath)


# --- the MEASURE shading's inputs (both renderers call these)


def shading_active(scene):
    return scene.strata.shading == "MEASURE"


def native_shading(shading):
    """The native renderer's shading for a scene shading: MEASURE is PBR over the colour map."""
    return "PBR" if shading == "MEASURE" else shading


def view_key(scene):
    """What the MEASURE colours depend on besides the meshes (cached views compare it)."""
    if not shading_active(scene):
        return None
    return (scene.strata.measure, tuple(round(v, 9) for v in value_range(scene)))


def map_image(kind):
    """The colour-map image of ``kind`` (made, filled and packed once; packed so a saved file
    keeps it)."""
    name = f"Strata Measure {kind.title()}"
    image = bpy.data.images.get(name)
    stamp = f"{kind}:{measure.MAP_WIDTH}:1"
    if image is None or image.get("strata_color_map") != stamp or tuple(image.size) != (measure.MAP_WIDTH, 2):
        if image is None:
            image = bpy.data.images.new(name, width=measure.MAP_WIDTH, height=2, alpha=True)
        elif tuple(image.size) != (measure.MAP_WIDTH, 2):
            image.scale(measure.MAP_WIDTH, 2)
        image.colorspace_settings.name = "sRGB"
        image.pixels.foreach_set(measure.map_image_pixels(kind))
        image.update()
        image.pack()
        image["strata_color_map"] = stamp
    return image


def layer_values(obj, depsgraph, kind):
    """The evaluated mesh's per-vertex values of the shown measure (NaN where there is none)."""
    mesh = obj.evaluated_get(depsgraph).data
    count = len(mesh.vertices)
    values = array("f", [math.nan]) * count
    attribute = mesh.attributes.get(measure.ATTRIBUTES[kind])
    if attribute is not None and attribute.domain == "POINT" and attribute.data_type == "FLOAT":
        attribute.data.foreach_get("value", values)
    return mesh, values


def shaded_uvs(obj, depsgraph, scene):
    """The corners' colour-map coordinates of a layer for the MEASURE shading (loop order)."""
    kind = scene.strata.measure
    mesh, values = layer_values(obj, depsgraph, kind)
    loop_vertices = bridge.ints(len(mesh.loops))
    mesh.loops.foreach_get("vertex_index", loop_vertices)
    lo, hi = value_range(scene)
    return _strata.measure_map_uvs(values, loop_vertices, lo, hi, measure.MAP_WIDTH)


def shaded_materials(obj, scene):
    """material_maps()-style dicts of the MEASURE shading, one per slot: the colour map as base
    colour, matte, no other map (the lighting still shows the shape)."""
    maps = materials.material_maps(None)
    maps.update(base_color=map_image(scene.strata.measure), base_color_factor=(1.0, 1.0, 1.0, 1.0),
                roughness_factor=1.0, metallic_factor=0.0, normal=None, height=None)
    return [dict(maps) for _ in range(max(1, len(obj.material_slots)))]


def apply_shading(layer, obj, depsgraph, scene):
    """Turns a gathered native layer dict (mesh with loop_uvs, materials) into its MEASURE
    shading in place: colour-map UVs and materials, no tint, no RTI. ``materials`` of the dict
    must be made by the caller from shaded_materials(); this sets the rest."""
    layer["mesh"]["loop_uvs"] = shaded_uvs(obj, depsgraph, scene)
    layer.pop("tint", None)
    layer["tint_strength"] = 0.0
    layer.pop("rti", None)


# --- legend


def add_legend(result, scene):
    """Draws the legend into a native render result (its pixels), when MEASURE asks for it; it
    is 40 % of the image's height (80 to 240 pixels)."""
    if shading_active(scene) and scene.strata.measure_legend:
        scale = unit_scale_mm(scene)
        lo, hi = value_range(scene)
        height = min(240, max(80, int(result["height"] * 0.4)))
        canvas = measure.legend_canvas(scene.strata.measure, (lo * scale, hi * scale), height=height)
        measure.overlay(result["pixels"], result["width"], result["height"], canvas)
    return result


_legend_textures = {}  # measure kind -> GPUTexture of its colour map, made on first draw


def _draw_legend():
    """POST_PIXEL handler: the colour bar and its values (mm) in 3D Views that show the layer
    view in MEASURE shading."""
    from . import viewport

    context = bpy.context
    scene = context.scene
    if scene is None or not shading_active(scene) or not viewport.is_enabled(context.space_data):
        return
    import blf
    import gpu
    from gpu_extras.presets import draw_texture_2d

    kind = scene.strata.measure
    texture = _legend_textures.get(kind)
    if texture is None:
        colors = measure.color_map(kind, 64)
        data = gpu.types.Buffer("FLOAT", 64 * 4, [c / 255.0 for color in colors for c in color + (255,)])
        texture = _legend_textures[kind] = gpu.types.GPUTexture((1, 64), format="SRGB8_A8", data=data)
    region = context.region
    x, top, height = region.width - 200, region.height - 40, 160  # left of the navigation gizmo
    gpu.state.blend_set("ALPHA")
    draw_texture_2d(texture, (x, top - height), 16, height)
    scale = unit_scale_mm(scene)
    lo, hi = value_range(scene)
    font = 0
    size = max(10, int(11 * context.preferences.system.ui_scale))
    if bpy.app.version >= (4, 0, 0):
        blf.size(font, size)
    else:
        blf.size(font, size, 72)
    blf.color(font, 1.0, 1.0, 1.0, 1.0)
    unit = " mm"
    for value, y in ((hi, top - 10), ((lo + hi) / 2, top - height / 2 - 4), (lo, top - height)):
        blf.position(font, x + 22, y, 0)
        blf.draw(font, measure.format_value(value * scale) + unit)
        unit = ""
    blf.position(font, x, top + 8, 0)
    blf.draw(font, "Thickness" if kind == "THICKNESS" else "Change (red: lost)")
    gpu.state.blend_set("NONE")


# --- panel


class STRATA_PT_measure(StrataSubPanel, bpy.types.Panel):
    bl_label = "Measure"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        scene = context.scene
        settings = scene.strata
        row = layout.row(align=True)
        row.operator(STRATA_OT_measure_thickness.bl_idname, text="Thickness")
        row.operator(STRATA_OT_measure_change.bl_idname, text="Change")
        layout.prop(settings, "shading")
        layout.prop(settings, "measure")
        layout.prop(settings, "measure_range_auto")
        if settings.measure_range_auto:
            lo, hi = value_range(scene)
            scale = unit_scale_mm(scene)
            layout.label(text=f"Range {measure.format_value(lo * scale)} to {measure.format_value(hi * scale)} mm")
        else:
            layout.prop(settings, "measure_range")
        layout.prop(settings, "measure_legend")
        pairs = stored_stats(scene).get(settings.measure, {}).get("pairs", [])
        scale = unit_scale_mm(scene)
        for pair in pairs:
            box = layout.box()
            box.label(text=f"{pair['layer']} \u2192 {pair['reference']}")
            for key, stats in pair["stats"].items():
                column = box.column(align=True)
                column.label(text=f"{key}  ({stats['vertex_count']:,} vertices)")
                column.label(text="min {}  5% {}  median {}".format(
                    *(measure.format_value(stats[k] * scale) for k in ("min", "p5", "median"))))
                column.label(text="95% {}  max {}  mean {}  mm".format(
                    *(measure.format_value(stats[k] * scale) for k in ("p95", "max", "mean"))))
                if stats["no_hit"]:
                    column.label(text=f"{stats['no_hit']:,} without a hit", icon="INFO")


classes = (STRATA_OT_measure_thickness, STRATA_OT_measure_change, STRATA_PT_measure)

register, _unregister = class_registration(classes, view3d_draws=((_draw_legend, "POST_PIXEL"),))


def unregister():
    _unregister()
    _legend_textures.clear()


def render_measure_figure(context, path, *, width=0, height=0, highlighted=1, v_alpha=0.8, range_mm=(3.5, 5.5)):
    """The guide's figure: Measure Thickness on the open scene, then Render Layer View from its
    camera in MEASURE shading with the legend, layer ``highlighted`` weighted by ``v_alpha`` (the
    coating seen through the paint), over a fixed range in mm. The scene's view settings are
    restored afterwards; the attributes and stats stay. Returns the written path."""
    from . import bridge as _bridge, render

    scene = context.scene
    settings = scene.strata
    objects = _bridge.layer_objects(scene)
    saved = (settings.shading, settings.v_alpha, settings.measure_range_auto, tuple(settings.measure_range),
             settings.measure_legend, [(o.strata.highlight, o.strata.tint_strength) for o in objects])
    try:
        measure_thickness(context)
        scale = unit_scale_mm(scene)
        settings.shading, settings.v_alpha, settings.measure_legend = "MEASURE", v_alpha, True
        settings.measure_range_auto = False
        settings.measure_range = (range_mm[0] / scale, range_mm[1] / scale)
        for index, obj in enumerate(objects):
            obj.strata.highlight = index == highlighted
        _image, written = render.render_to_image(context, filepath=path, width=width, height=height)
        return written
    finally:
        (settings.shading, settings.v_alpha, settings.measure_range_auto, settings.measure_range,
         settings.measure_legend, layer_state) = saved
        for obj, (highlight, tint_strength) in zip(objects, layer_state):
            obj.strata.highlight, obj.strata.tint_strength = highlight, tint_strength

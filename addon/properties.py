# SPDX-License-Identifier: GPL-3.0-or-later
"""Strata's settings on objects (``Object.strata``) and scenes (``Scene.strata``).

The names here are public (docs and scripts use them): see docs/architecture.md §9.
"""

import bpy
from bpy.props import (
    BoolProperty,
    EnumProperty,
    FloatProperty,
    FloatVectorProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)
from bpy.types import PropertyGroup

from .pure import layers
from .registration import class_registration

MAX_LAYERS = layers.MAX_LAYERS


def _redraw_views(_self, context):
    # settings that the layer view reads take effect on the next redraw
    screen = getattr(context, "screen", None)
    if screen is None:
        return
    for area in screen.areas:
        if area.type == "VIEW_3D":
            area.tag_redraw()


def _pick_listed_object(settings, context):
    # a click on a row of the layer list picks that layer, as a click in the outliner does: it
    # becomes the only selected object and the active one (ui.py makes the list follow back)
    scene = settings.id_data
    if not 0 <= settings.active_layer_index < len(scene.objects):
        return
    obj = scene.objects[settings.active_layer_index]
    view_layer = context.view_layer
    if view_layer is None or view_layer.objects.active == obj or obj.name not in view_layer.objects:
        return
    for other in view_layer.objects.selected:
        other.select_set(False)
    obj.select_set(True)
    view_layer.objects.active = obj


class StrataObjectSettings(PropertyGroup):
    is_layer: BoolProperty(
        name="Layer",
        description="This mesh is one material layer of the artifact",
        default=False,
        update=_redraw_views,
    )
    layer_index: IntProperty(
        name="Layer Index",
        description="Position of the layer: 0 is the outermost, higher numbers lie further inside",
        default=0,
        min=0,
        max=MAX_LAYERS - 1,
        update=_redraw_views,
    )
    highlight: BoolProperty(
        name="Highlight",
        description="Highlighted layers get the share v\u03b1 of the layer view's weight",
        default=False,
        update=_redraw_views,
    )
    tint: FloatVectorProperty(
        name="Tint",
        description="Colour that marks this layer in the layer view (used with Tint Strength)",
        subtype="COLOR",
        size=3,
        min=0.0,
        max=1.0,
        default=(1.0, 1.0, 1.0),
        update=_redraw_views,
    )
    tint_strength: FloatProperty(
        name="Tint Strength",
        description="0 shows the layer's own material, 1 shows its tint colour lit by the headlight",
        default=0.0,
        min=0.0,
        max=1.0,
        subtype="FACTOR",
        update=_redraw_views,
    )
    is_window: BoolProperty(
        name="Window",
        description="This cube empty is a transparent window of the print export",
        default=False,
    )
    is_section: BoolProperty(
        name="Section",
        description="This empty is a section plane: its XY plane cuts the artifact, and the side its +Z axis "
        "points to is removed",
        default=False,
    )
    # the layer view hides the layer objects' own drawing; these keep what the user had
    view_hidden: BoolProperty(
        name="Hidden by Layer View",
        description="The layer view hid this object's own drawing and restores it when switched off",
        default=False,
        options={"HIDDEN"},
    )
    view_saved_hide: BoolProperty(
        name="Saved Hide State",
        description="Whether the object was hidden before the layer view hid it",
        default=False,
        options={"HIDDEN"},
    )


class StrataSceneSettings(PropertyGroup):
    view_mode: EnumProperty(
        name="Mode",
        description="How the layers are combined in the layer view and in renders",
        items=(
            ("LAYERS", "Layers", "Nearest front-facing fragment of every layer, weighted by highlight and v\u03b1"),
            ("ALPHA_BLEND", "Alpha Blend", "Plain alpha blending of all fragments, for comparison (the paper's Figure 3)"),
        ),
        default="LAYERS",
        update=_redraw_views,
    )
    shading: EnumProperty(
        name="Shading",
        description="How each layer's surface is shaded",
        items=(
            ("GEOMETRY", "Geometry", "Base colour lit by the headlight, geometric normals only"),
            ("NORMAL", "Normal Map", "Geometry plus the material's normal map"),
            ("PBR", "PBR", "Full metallic-roughness shading with every texture map"),
            ("MEASURE", "Measure", "Each layer coloured by its measured thickness or change (Measure panel)"),
        ),
        default="PBR",
        update=_redraw_views,
    )
    measure: EnumProperty(
        name="Measure",
        description="Which measurement the Measure shading shows",
        items=(
            ("THICKNESS", "Thickness", "Distance of each layer to the next inner one (strata_thickness), viridis"),
            ("CHANGE", "Change", "Signed distance to a reference survey (strata_change), red where material was lost"),
        ),
        default="THICKNESS",
        update=_redraw_views,
    )
    measure_range_auto: BoolProperty(
        name="Automatic Range",
        description="Colour range from the last measurement's statistics (5th to 95th percentile; symmetric for change)",
        default=True,
        update=_redraw_views,
    )
    measure_range: FloatVectorProperty(
        name="Range",
        description="Values at the colour map's two ends (scene units), used when the range is not automatic",
        size=2,
        default=(0.0, 0.01),
        subtype="NONE",
        unit="LENGTH",
        update=_redraw_views,
    )
    measure_legend: BoolProperty(
        name="Legend on Renders",
        description="Render Layer View draws the Measure shading's legend (colours, values in mm) into its image",
        default=True,
    )
    v_alpha: FloatProperty(
        name="v\u03b1",
        description=(
            "Share of the weight given to highlighted layers: 1 shows only highlighted layers, "
            "0 only the others"
        ),
        default=0.5,
        min=0.0,
        max=1.0,
        subtype="FACTOR",
        update=_redraw_views,
    )
    use_section: BoolProperty(
        name="Section View",
        description=(
            "Show the layer view and Render Layer View sawn off at the active section plane: the side its "
            "arrow points to is removed and each layer's band is capped in its tint"
        ),
        default=False,
        update=_redraw_views,
    )
    blend_opacity: FloatProperty(
        name="Blend Opacity",
        description="Opacity of every fragment in the Alpha Blend comparison mode",
        default=0.5,
        min=0.0,
        max=1.0,
        subtype="FACTOR",
        update=_redraw_views,
    )
    epoch: FloatProperty(
        name="Epoch",
        description="Point in the artifact's history that is shown (keyframe it to animate aging)",
        default=0.0,
        options={"ANIMATABLE"},
        update=_redraw_views,
    )
    export_dir: StringProperty(
        name="Export Folder",
        description="Folder that the transparent print export writes into",
        default="//print/",
        subtype="DIR_PATH",
    )
    last_export_dir: StringProperty(
        name="Last Export Folder",
        description="Absolute folder of the last successful print export (where Preview Print looks, and "
        "where the export's folder browser opens)",
        default="",
        subtype="DIR_PATH",
    )
    inset: FloatProperty(
        name="Inset per Layer",
        description="Each inner layer's window is smaller by this much on every side, so the print shows a stepped opening",
        default=0.02,
        min=0.0,
        soft_max=1.0,
        subtype="DISTANCE",
        unit="LENGTH",
    )
    export_stl: BoolProperty(name="STL", description="Write one binary STL per layer (millimetres)", default=True)
    export_png: BoolProperty(name="PNG", description="Write the rewritten RGBA textures", default=True)
    export_obj: BoolProperty(name="OBJ", description="Write an OBJ + MTL of the whole artifact", default=True)
    export_3mf: BoolProperty(name="3MF", description="Write a textured 3MF of the whole artifact", default=True)
    active_layer_index: IntProperty(
        name="Active Layer",
        description="Row of the layer list that is selected: its layer is the active object",
        default=0,
        min=0,
        update=_pick_listed_object,
    )


classes = (StrataObjectSettings, StrataSceneSettings)


_register_classes, _unregister_classes = class_registration(classes)


def register():
    _register_classes()
    bpy.types.Object.strata = PointerProperty(type=StrataObjectSettings)
    bpy.types.Scene.strata = PointerProperty(type=StrataSceneSettings)


def unregister():
    del bpy.types.Scene.strata
    del bpy.types.Object.strata
    _unregister_classes()

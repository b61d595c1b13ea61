# SPDX-License-Identifier: GPL-3.0-or-later
"""The Strata tab in the 3D View sidebar."""

import bpy

from . import bridge, viewport
from .registration import StrataPanel, StrataSubPanel, class_registration


class STRATA_UL_layers(bpy.types.UIList):
    """Layer objects of the scene, outermost first"""

    def draw_item(self, _context, layout, _data, item, _icon, _active_data, _active_property, _index=0, _flt_flag=0):
        settings = item.strata
        row = layout.row(align=True)
        row.label(text=f"{settings.layer_index}")
        row.prop(item, "name", text="", emboss=False, icon="MESH_DATA")
        row.prop(settings, "highlight", text="", icon="SOLO_ON" if settings.highlight else "SOLO_OFF", emboss=False)
        row.prop(settings, "tint", text="")

    def filter_items(self, _context, data, propname):
        objects = getattr(data, propname)
        flags = [self.bitflag_filter_item if (o.type == "MESH" and o.strata.is_layer) else 0 for o in objects]
        ranked = sorted(range(len(objects)), key=lambda i: (objects[i].strata.layer_index, objects[i].name))
        order = [0] * len(objects)
        for rank, i in enumerate(ranked):
            order[i] = rank
        return flags, order


class STRATA_PT_main(StrataPanel, bpy.types.Panel):
    bl_label = "Strata Layers"

    def draw(self, context):
        layout = self.layout
        scene = context.scene
        row = layout.row()
        row.template_list("STRATA_UL_layers", "", scene, "objects", scene.strata, "active_layer_index", rows=4)
        column = row.column(align=True)
        column.operator("strata.move_layer", icon="TRIA_UP", text="").direction = "OUTWARD"
        column.operator("strata.move_layer", icon="TRIA_DOWN", text="").direction = "INWARD"
        layout.operator("strata.make_layers", icon="MOD_SOLIDIFY")
        if not bridge.layer_objects(scene):
            layout.label(text="Select the layer meshes, then Make Layers", icon="INFO")
            layout.operator_menu_enum("strata.add_sample_artifact", "kind", text="Add Sample Artifact", icon="ADD")

        obj = context.active_object
        if obj is not None and obj.type == "MESH" and obj.strata.is_layer:
            box = layout.box()
            box.use_property_split = True
            box.label(text=obj.name, icon="MESH_DATA")
            box.prop(obj.strata, "layer_index")
            box.prop(obj.strata, "highlight")
            box.prop(obj.strata, "tint")
            box.prop(obj.strata, "tint_strength")


class STRATA_PT_view(StrataSubPanel, bpy.types.Panel):
    bl_label = "Layer View"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        settings = context.scene.strata
        viewport.draw_panel(layout, context)
        layout.prop(settings, "view_mode")
        layout.prop(settings, "shading")
        if settings.view_mode == "LAYERS":
            layout.prop(settings, "v_alpha")
        else:
            layout.prop(settings, "blend_opacity")
        layout.prop(settings, "epoch")


class STRATA_PT_windows(StrataSubPanel, bpy.types.Panel):
    bl_label = "Print Windows"

    def draw(self, context):
        layout = self.layout
        windows = bridge.window_objects(context.scene)
        for window in windows:
            row = layout.row()
            row.label(text=window.name, icon="CUBE")
            row.prop(window.strata, "is_window", text="")
        if not windows:
            layout.label(text="No windows yet", icon="INFO")
        layout.operator("strata.add_window", icon="ADD")


classes = (STRATA_UL_layers, STRATA_PT_main, STRATA_PT_view, STRATA_PT_windows)

register, unregister = class_registration(classes)

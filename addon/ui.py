# SPDX-License-Identifier: GPL-3.0-or-later
"""The Strata tab in the 3D View sidebar."""

import bpy
from bpy.app.handlers import persistent

from . import bridge, viewport
from .registration import StrataPanel, StrataSubPanel, class_registration


class STRATA_UL_layers(bpy.types.UIList):
    """Layer objects of the scene, outermost first"""

    def draw_item(self, _context, layout, _data, item, _icon, _active_data, _active_property, _index=0, _flt_flag=0):
        # at the sidebar's default width the name must read: the star and the tint swatch get
        # narrow fixed columns and the name takes the rest of the row (the order is the list's
        # order, outermost first, and the index is in the box below, so it needs no column here)
        settings = item.strata
        row = layout.row(align=True)
        row.prop(item, "name", text="", emboss=False)
        star = row.operator("strata.highlight_layer", text="", icon="SOLO_ON" if settings.highlight else "SOLO_OFF",
                            emboss=False)
        star.layer = item.name
        swatch = row.row()
        swatch.ui_units_x = 0.8
        swatch.prop(settings, "tint", text="")

    def filter_items(self, _context, data, propname):
        objects = getattr(data, propname)
        flags = [self.bitflag_filter_item if (o.type == "MESH" and o.strata.is_layer) else 0 for o in objects]
        ranked = sorted(range(len(objects)), key=lambda i: (objects[i].strata.layer_index, objects[i].name))
        order = [0] * len(objects)
        for rank, i in enumerate(ranked):
            order[i] = rank
        return flags, order


def listed_layer(context):
    """The layer whose settings the panel shows: the active object when it is a layer (the list
    follows it), else the list's selected row, so the settings stay reachable whatever is active."""
    scene = context.scene
    obj = context.view_layer.objects.active
    if obj is not None and obj.type == "MESH" and obj.strata.is_layer:
        return obj
    index = scene.strata.active_layer_index
    obj = scene.objects[index] if 0 <= index < len(scene.objects) else None
    return obj if obj is not None and obj.type == "MESH" and obj.strata.is_layer else None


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
        layout.operator("strata.make_layers", text="Make Layers", icon="MOD_SOLIDIFY")
        if not bridge.layer_objects(scene):
            layout.label(text="Select the layer meshes", icon="INFO")
            row = layout.row(align=True)  # one click for the painted vessel, the menu for the others
            row.operator("strata.add_sample_artifact", text="Add Sample", icon="ADD").kind = "VESSEL"
            row.operator_menu_enum("strata.add_sample_artifact", "kind", text="", icon="DOWNARROW_HLT")

        obj = listed_layer(context)
        if obj is not None:
            box = layout.box()
            box.label(text=obj.name, icon="MESH_DATA")
            column = box.column()
            column.use_property_split = True
            column.use_property_decorate = False
            column.prop(obj.strata, "layer_index", text="Index")
            column.prop(obj.strata, "highlight", text="Highlight")
            column.prop(obj.strata, "tint", text="Tint")
            column.prop(obj.strata, "tint_strength", text="Strength")


def _list_follows_active_object(*_args):
    """msgbus callback: when the active object changes to a layer, the list's row follows it."""
    context = bpy.context
    scene, view_layer = getattr(context, "scene", None), getattr(context, "view_layer", None)
    if scene is None or view_layer is None or view_layer.objects.active is None:
        return
    obj = view_layer.objects.active
    if obj.type != "MESH" or not obj.strata.is_layer:
        return
    index = scene.objects.find(obj.name)
    if index >= 0 and scene.strata.active_layer_index != index:
        scene.strata.active_layer_index = index


_MSGBUS_OWNER = object()


def _subscribe():
    bpy.msgbus.clear_by_owner(_MSGBUS_OWNER)
    bpy.msgbus.subscribe_rna(key=(bpy.types.LayerObjects, "active"), owner=_MSGBUS_OWNER, args=(),
                             notify=_list_follows_active_object)


@persistent
def _on_load_post(*_args):
    _subscribe()  # loading a file clears every msgbus subscription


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

_register_classes, _unregister_classes = class_registration(classes)


def register():
    _register_classes()
    _subscribe()
    bpy.app.handlers.load_post.append(_on_load_post)


def unregister():
    if _on_load_post in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.remove(_on_load_post)
    bpy.msgbus.clear_by_owner(_MSGBUS_OWNER)
    _unregister_classes()

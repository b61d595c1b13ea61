# SPDX-License-Identifier: GPL-3.0-or-later
"""Operators of the layer model: make layers, reorder them, add a window."""

import bpy
from bpy.props import EnumProperty, StringProperty
from mathutils import Vector

from . import _strata, bridge, jobs, validation
from .pure import layers
from .registration import class_registration, poll_failed

NO_MESH_SELECTED = "Select the meshes that make up the artifact's layers (click them in the 3D View)"
NO_ACTIVE_LAYER = "Pick a layer in the list first"


def selected_objects(context):
    """The view layer's selection. Not context.selected_objects: in a 3D View with the layer view
    on that leaves out the layers, which are not in the view's local view."""
    view_layer = context.view_layer
    return list(view_layer.objects.selected) if view_layer is not None else []


class NoLayersToMake(Exception):
    """The selection cannot be made layers (none, or too many meshes): nothing was changed."""


class STRATA_OT_make_layers(jobs.NativeJobOperator, bpy.types.Operator):
    """Make the selected meshes the layers of one artifact, ordered outermost first"""

    bl_idname = "strata.make_layers"
    bl_label = "Make Layers from Selection"
    bl_options = {"REGISTER", "UNDO"}

    # the nesting tests build each mesh's halfedge mesh: seconds for a scan of millions of
    # triangles, so from the UI they run on a worker with a progress bar (Esc cancels)
    job_title = "Make Layers"
    job_cancelled_message = "Make Layers cancelled: the layers are as they were"
    job_errors = (_strata.Error, ValueError, NoLayersToMake)
    job_thread_name = "strata-make-layers"

    _selected = ()

    @classmethod
    def poll(cls, context):
        return any(o.type == "MESH" for o in selected_objects(context)) or poll_failed(cls, NO_MESH_SELECTED)

    def _select(self, context):
        """The selected meshes; NoLayersToMake (reported, nothing changed) when none or too many."""
        selected = [o for o in selected_objects(context) if o.type == "MESH"]
        if not selected:
            raise NoLayersToMake(NO_MESH_SELECTED)
        if len(selected) > layers.MAX_LAYERS:
            raise NoLayersToMake(f"{len(selected)} meshes selected; Strata supports up to {layers.MAX_LAYERS} layers")
        self._selected = selected
        return selected

    def run_now(self, context):
        function, arguments = self.job_call(context)
        return self.job_done(context, function(**arguments))

    def job_call(self, context):
        return _strata.nesting_order, {"meshes": validation.nesting_meshes(context, self._select(context))}

    def job_done(self, context, result):
        selected = self._selected
        order, warning = validation.order_of(selected, result)
        if warning:
            self.report({"WARNING"}, warning)
        released = [o for o in bridge.layer_objects(context.scene) if o not in selected]
        for obj in released:
            obj.strata.is_layer = False
        for index, position in enumerate(order):
            settings = selected[position].strata
            settings.is_layer = True
            settings.layer_index = index
            if tuple(settings.tint) == (1.0, 1.0, 1.0):
                settings.tint = layers.default_tint(index)
        names = ", ".join(selected[p].name for p in order)
        note = f"; {len(released)} earlier layer(s) released" if released else ""
        self.report({"INFO"}, f"{len(selected)} layers, outermost first: {names}{note}")
        return {"FINISHED"}

    def report_failure(self, error):
        if isinstance(error, NoLayersToMake):  # the selection: its message is the whole story
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        return super().report_failure(error)


class STRATA_OT_move_layer(bpy.types.Operator):
    """Move the active layer one step outward or inward"""

    bl_idname = "strata.move_layer"
    bl_label = "Move Layer"
    bl_options = {"REGISTER", "UNDO"}

    direction: EnumProperty(
        name="Direction",
        description="Outward swaps with the layer outside it, inward with the one inside it",
        items=(("OUTWARD", "Outward", "Towards layer 0"), ("INWARD", "Inward", "Towards the core")),
        default="OUTWARD",
    )

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        return (obj is not None and obj.strata.is_layer) or poll_failed(cls, NO_ACTIVE_LAYER)

    def execute(self, context):
        ordered = bridge.layer_objects(context.scene)
        current = context.active_object
        position = ordered.index(current)
        target = position - 1 if self.direction == "OUTWARD" else position + 1
        if not 0 <= target < len(ordered):
            self.report({"INFO"}, f"'{current.name}' is already the {'outermost' if target < 0 else 'innermost'} layer")
            return {"CANCELLED"}
        ordered[position], ordered[target] = ordered[target], ordered[position]
        for index, obj in enumerate(ordered):  # renumber 0..k-1: indices stay dense
            obj.strata.layer_index = index
        return {"FINISHED"}


class STRATA_OT_highlight_layer(bpy.types.Operator):
    """Star this layer: highlighted layers get the share vα of the layer view's weight (click again to unstar)"""

    # The layer list's star. An icon-only property button would name its undo step after its
    # tooltip sentence; an operator's step is named after its label, "Highlight Layer"
    bl_idname = "strata.highlight_layer"
    bl_label = "Highlight Layer"
    bl_options = {"REGISTER", "UNDO"}

    layer: StringProperty(name="Layer", description="Name of the layer object to star or unstar")

    def execute(self, context):
        obj = context.scene.objects.get(self.layer)
        if obj is None or obj.type != "MESH" or not obj.strata.is_layer:
            self.report({"ERROR"}, f"'{self.layer}' is not a layer of this scene")
            return {"CANCELLED"}
        obj.strata.highlight = not obj.strata.highlight
        return {"FINISHED"}


class STRATA_OT_add_window(bpy.types.Operator):
    """Add a transparent print window: a cube empty that reaches from the front of the
    selection (or of the layers) halfway into it"""

    bl_idname = "strata.add_window"
    bl_label = "Add Window"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        targets = [o for o in selected_objects(context) if o.type == "MESH"] or bridge.layer_objects(context.scene)
        if targets:
            corners = [o.matrix_world @ Vector(c) for o in targets for c in o.bound_box]
            lo = Vector(min(c[i] for c in corners) for i in range(3))
            hi = Vector(max(c[i] for c in corners) for i in range(3))
        else:
            lo = context.scene.cursor.location - Vector((1, 1, 1))
            hi = context.scene.cursor.location + Vector((1, 1, 1))
        size = hi - lo
        # Blender's front view looks along +Y: the window opens the -Y side down to the middle
        centre = Vector(((lo.x + hi.x) / 2, lo.y, (lo.z + hi.z) / 2))
        half = Vector((max(size.x, 1e-3) / 4, max(size.y, 1e-3) / 2, max(size.z, 1e-3) / 4))

        window = bpy.data.objects.new("Strata Window", None)
        window.empty_display_type = "CUBE"
        window.empty_display_size = 1.0
        window.location = centre
        window.scale = half
        window.strata.is_window = True
        context.collection.objects.link(window)
        for obj in selected_objects(context):
            obj.select_set(False)
        window.select_set(True)
        context.view_layer.objects.active = window
        self.report({"INFO"}, f"Added '{window.name}': move and scale it to choose what becomes transparent")
        return {"FINISHED"}


classes = (STRATA_OT_make_layers, STRATA_OT_move_layer, STRATA_OT_highlight_layer, STRATA_OT_add_window)


register, unregister = class_registration(classes)

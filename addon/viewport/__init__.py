# SPDX-License-Identifier: GPL-3.0-or-later
"""The live layer view in Blender's 3D Viewport (ARCHITECTURE.md §4): its operator, its panel
rows and the handlers that keep it in step with the scene. One job per module:

- ``local_view``: hiding Blender's own drawing of the layers per 3D View (which layers it draws,
  and how they are read, is the gatherer's: ``strata.gather``);
- ``gpu_view``: the GPU resources and passes; ``shaders``: building its GLSL;
- ``cpu_view``: the CPU renderer's image of the same view (the fallback, and the tests' reference);
- ``draw``: the draw handler and the state of which 3D Views show the view.
"""

import bpy
from bpy.app.handlers import persistent

from .. import bridge, gather
from ..registration import NO_LAYERS, class_registration, poll_failed
from . import cpu_view, draw, gpu_view, local_view
from .cpu_view import native_image
from .draw import (disable_all, error_message, fallback, frame_time_ms, handler_installed, is_enabled, notes,
                   renderer, set_enabled, sync_display)
from .local_view import restore_all

visible_layers = gather.visible_layers  # for measure_ops, which asks the viewport

NEEDS_3D_VIEW = "The layer view draws in a 3D View of Blender's window (not in --background)"

__all__ = ("cpu_view", "disable_all", "draw", "draw_panel", "error_message", "fallback", "frame_time_ms",
           "gpu_view", "handler_installed", "is_enabled", "local_view", "native_image", "notes", "renderer",
           "restore_all", "set_enabled", "sync_display", "visible_layers")


class STRATA_OT_layer_view_toggle(bpy.types.Operator):
    """Show the artifact's layers in this 3D View: every layer's nearest surface, weighted by highlight and v\u03b1"""

    bl_idname = "strata.layer_view_toggle"
    bl_label = "Layer View"
    bl_options = {"REGISTER"}

    @classmethod
    def poll(cls, context):
        space = context.space_data
        if bpy.app.background or space is None or space.type != "VIEW_3D":
            return poll_failed(cls, NEEDS_3D_VIEW)
        return is_enabled(space) or bool(bridge.layer_objects(context.scene)) or poll_failed(cls, NO_LAYERS)

    def execute(self, context):
        try:
            set_enabled(context.space_data, not is_enabled(context.space_data), context.scene)
        except RuntimeError as error:
            self.report({"ERROR"}, f"Layer view: {error}")
            return {"CANCELLED"}
        return {"FINISHED"}


def draw_panel(layout, context):
    """The layer view's rows of STRATA_PT_view: the toggle, its frame time, any error."""
    space = context.space_data
    if bpy.app.background or space is None or space.type != "VIEW_3D":
        return
    on = is_enabled(space)
    layout.operator("strata.layer_view_toggle", text="Layer View", icon="HIDE_OFF" if on else "HIDE_ON", depress=on)
    if draw.gpu_error is not None and on:
        box = layout.box()
        if draw.fallback_view.error is None:
            box.label(text="GPU layer view unavailable: showing the CPU renderer's image", icon="ERROR")
        else:
            box.label(text="Layer view unavailable on this GPU and CPU render failed", icon="ERROR")
        box.label(text=draw.gpu_error[:200])
        if draw.fallback_view.error is not None:
            box.label(text=draw.fallback_view.error[:200])
    elif on and not gather.visible_layers(context.scene):
        layout.label(text="No visible layers", icon="INFO")
    elif on:
        ms = frame_time_ms(space)
        layout.label(text=f"Frame time: {ms:.1f} ms" if ms is not None else "Frame time: -", icon="TIME")
    left_out = notes() if on else []
    if left_out:  # the view draws on without what it cannot read; a render or an export would refuse
        box = layout.box()
        for note in left_out[:6]:
            box.label(text=note[:200], icon="ERROR")
        if len(left_out) > 6:
            box.label(text=f"... and {len(left_out) - 6} more")


# --- handlers: depsgraph changes, undo, file load


@persistent
def _on_depsgraph_update(scene, depsgraph):
    draw.scene_generation += 1
    live = draw.gpu_renderer
    if live is not None:
        for update in depsgraph.updates:
            data = update.id
            if isinstance(data, bpy.types.Object):
                if update.is_updated_geometry or update.is_updated_transform:
                    live.object_updated(data.original)
            elif isinstance(data, bpy.types.Mesh):
                live.mark_mesh_dirty(data.original.as_pointer())
            elif isinstance(data, (bpy.types.Material, bpy.types.NodeTree)):
                live.mark_dirty(geometry=False, material=True)
            elif isinstance(data, bpy.types.Image):
                live.drop_textures()
    if draw.enabled_spaces:
        sync_display(scene)


@persistent
def _on_undo(scene, *_args):
    live = draw.gpu_renderer
    if live is not None:
        live.mark_dirty()
        live.drop_textures()
    if draw.enabled_spaces:
        sync_display(scene)


@persistent
def _on_load_pre(*_args):
    disable_all(give_back=False)


@persistent
def _on_save_pre(*_args):
    # the file is written with every 3D View out of the layer view's local view: opened in a
    # Blender without Strata it shows every object; save_post takes the layers out again
    local_view.leave_for_save()


@persistent
def _on_save_post(*_args):
    local_view.resume_after_save()
    if draw.enabled_spaces:
        sync_display()


@persistent
def _on_load_post(*_args):
    # the view is off after loading: a file saved while it was on gets its objects back
    restore_all()


_HANDLERS = (
    ("depsgraph_update_post", _on_depsgraph_update),
    ("undo_post", _on_undo),
    ("redo_post", _on_undo),
    ("load_pre", _on_load_pre),
    ("load_post", _on_load_post),
    ("save_pre", _on_save_pre),
    ("save_post", _on_save_post),
    ("save_post_fail", _on_save_post),  # Blender 4.2+; a failed save gives the views back too
)

classes = (STRATA_OT_layer_view_toggle,)


_register_classes, _unregister_classes = class_registration(classes)


def register():
    _register_classes()
    for name, function in _HANDLERS:
        if hasattr(bpy.app.handlers, name):
            getattr(bpy.app.handlers, name).append(function)


def unregister():
    for name, function in _HANDLERS:
        handlers = getattr(bpy.app.handlers, name, ())
        if function in handlers:
            handlers.remove(function)
    try:
        disable_all()
    except (AttributeError, RuntimeError):  # restricted context (e.g. quitting): nothing to give back
        disable_all(give_back=False)
    _unregister_classes()

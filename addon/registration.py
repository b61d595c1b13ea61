# SPDX-License-Identifier: GPL-3.0-or-later
"""What every Strata module shares with Blender's class registry: where its panels go, and
the register()/unregister() pair for its ``classes`` tuple.

It imports nothing of the add-on, so any module can use it (ui.py cannot be that place: it
imports the viewport package, which imports rti.py, which has a panel of its own).
"""

import bpy


class StrataPanel:
    """Mixin of every Strata panel: the Strata tab of the 3D View's sidebar."""

    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Strata"


class StrataSubPanel(StrataPanel):
    """Mixin of a panel nested in the main Strata panel (ui.STRATA_PT_main)."""

    bl_parent_id = "STRATA_PT_main"


def class_registration(classes, menu_entries=(), view3d_draws=()):
    """(register, unregister) for a module: register ``classes`` in order, then append each
    ``(menu_name, draw_function)`` entry to the menu ``bpy.types.<menu_name>``, then add each
    ``(callback, draw_type)`` of ``view3d_draws`` as a 3D View draw handler of its main region
    (not in --background, where nothing draws); unregister undoes all of it in reverse order (a
    class is registered after those it refers to). Menus are looked up when registering, not at
    import time."""
    handles = []

    def register():
        for cls in classes:
            bpy.utils.register_class(cls)
        for menu_name, draw in menu_entries:
            getattr(bpy.types, menu_name).append(draw)
        if not bpy.app.background:
            for callback, draw_type in view3d_draws:
                handles.append(bpy.types.SpaceView3D.draw_handler_add(callback, (), "WINDOW", draw_type))

    def unregister():
        while handles:
            bpy.types.SpaceView3D.draw_handler_remove(handles.pop(), "WINDOW")
        for menu_name, draw in reversed(menu_entries):
            getattr(bpy.types, menu_name).remove(draw)
        for cls in reversed(classes):
            bpy.utils.unregister_class(cls)

    return register, unregister


# the reason shared by every operator that needs layers
NO_LAYERS = "No layers yet: select the layer meshes and press Make Layers (or Add Sample)"


def poll_failed(cls, message):
    """What an operator's poll() returns when it cannot run: False, with ``message`` shown as the
    greyed-out button's tooltip and raised to a script as the error of bpy.ops (poll_message_set,
    Blender 3.0+), so the user and the script both read why."""
    if hasattr(cls, "poll_message_set"):
        cls.poll_message_set(message)
    return False

# SPDX-License-Identifier: GPL-3.0-or-later
"""Hiding Blender's own drawing of the layers per 3D View (which layers the view draws is
gather.visible_layers).

In each 3D View that shows the layer view, the layers are left out with local view (every object
but the layers is in that view's local view), so the objects stay visible everywhere else: other
3D Views, the outliner, renders. Saving leaves the local view for the file's sake; switching off
and unregistering leave it too.
"""

import bpy


# Blender's own drawing of the layers is hidden per 3D View with local view (the same as the
# user's View > Local View): the layer view's space shows every object but the layers, while the
# objects' visibility (outliner eye, renders, every other 3D View) is left as the user set it.
# _owned: space pointer -> True when the layer view entered that space's local view (it leaves it
# again), False when the user was already in local view (then only the layers are taken out of
# it, and put back in when the view is switched off).
# Object.local_view_set is idempotent; Object.local_view_get is not used: in Blender 3.4 it
# answers False for objects that are in the local view.
_owned = {}


def _is_layer(obj):
    return obj.type == "MESH" and obj.strata.is_layer


def _space_areas():
    """(window, area, space) of every 3D View of every window."""
    wm = bpy.context.window_manager
    for window in getattr(wm, "windows", ()):
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                yield window, area, area.spaces.active


def _find_space(key):
    return next(((w, a, s) for w, a, s in _space_areas() if s.as_pointer() == key), (None, None, None))


def _toggle_local_view(window, area):
    """Blender's own local view toggle in ``area``, without moving the user's view: called from a
    script it does not animate, and leaving would jump back to where the view was when entering,
    so the view is put back as it is now."""
    region = next(r for r in area.regions if r.type == "WINDOW")
    r3d = area.spaces.active.region_3d
    view = (r3d.view_perspective, r3d.view_location.copy(), r3d.view_rotation.copy(), r3d.view_distance,
            r3d.view_camera_zoom, tuple(r3d.view_camera_offset))
    with bpy.context.temp_override(window=window, area=area, region=region):
        result = bpy.ops.view3d.localview(frame_selected=False)
    (r3d.view_perspective, r3d.view_location, r3d.view_rotation, r3d.view_distance, r3d.view_camera_zoom,
     r3d.view_camera_offset) = view
    return result == {"FINISHED"}


def _enter_local_view(window, area, view_layer):
    """Local view in ``area`` with every object of the view layer but the layers; False when the
    view layer shows nothing (there is then nothing to hide)."""
    objects = view_layer.objects
    selected, active = list(objects.selected), objects.active
    seed = next((o for o in objects if o.visible_get(view_layer=view_layer)), None)
    if seed is None:
        return False
    for obj in selected:
        obj.select_set(False)
    seed.select_set(True)  # the toggle takes the selection into local view; it must not be empty
    try:
        entered = _toggle_local_view(window, area)
    finally:  # the user's selection and active object are kept
        seed.select_set(False)
        for obj in selected:
            obj.select_set(True)
        objects.active = active
    return entered


def _sync_space(space, view_layer):
    """Takes the layers out of the space's local view; where the layer view owns that local view,
    every other object is in it (new objects, released layers, undo)."""
    owned = _owned.get(space.as_pointer())
    for obj in view_layer.objects:
        if _is_layer(obj):
            obj.local_view_set(space, False)
        elif owned:
            obj.local_view_set(space, True)


def _hide_layers_in(key, view_layer):
    window, area, space = _find_space(key)
    if space is None:
        return
    if key not in _owned or space.local_view is None:  # new, or the user left it: take it (again)
        _owned.pop(key, None)
        if space.local_view is not None:
            _owned[key] = False  # the user's own local view
        elif _enter_local_view(window, area, view_layer):
            _owned[key] = True
        else:
            return
    _sync_space(space, view_layer)


def _show_layers_in(key, view_layer):
    """Undoes _hide_layers_in: leaves the local view the layer view entered, or puts the layers
    back into the user's own local view."""
    owned = _owned.pop(key, None)
    window, area, space = _find_space(key)
    if space is None or space.local_view is None:
        return
    if owned:
        _toggle_local_view(window, area)
    elif owned is False:
        for obj in view_layer.objects:
            if _is_layer(obj):
                obj.local_view_set(space, True)


_syncing = False  # entering local view and local_view_set send depsgraph updates, which sync again


def sync(enabled_spaces):
    """Keeps Blender's own drawing of the layers out of every 3D View whose space pointer is in
    ``enabled_spaces`` (new layers, released layers and undo included) and gives it back to the
    others."""
    global _syncing
    view_layer = bpy.context.view_layer
    if view_layer is None or bpy.app.background or _syncing:
        return
    _syncing = True
    try:
        for key in list(_owned):
            if key not in enabled_spaces:
                _show_layers_in(key, view_layer)
        for key in enabled_spaces:
            _hide_layers_in(key, view_layer)
    finally:
        _syncing = False


def restore_all():
    """Gives back every object that an earlier version of the add-on hid with hide_set (per view
    layer) and saved in a file: those files open with every object as the user left it."""
    for obj in bpy.data.objects:
        if obj.strata.view_hidden:
            try:
                obj.hide_set(obj.strata.view_saved_hide)
            except RuntimeError:
                pass  # not in the active view layer
            obj.strata.view_hidden = False



def leave_for_save():
    """Before a save: every 3D View leaves the layer view's local view, so the file opened in a
    Blender without Strata shows every object; until resume_after_save no update may sync the
    views back into local view."""
    global _syncing
    view_layer = bpy.context.view_layer
    _syncing = True
    for key in list(_owned):
        _show_layers_in(key, view_layer)


def resume_after_save():
    global _syncing
    _syncing = False


def forget():
    """Drops the record of which local views the layer view owns (a file is being replaced)."""
    _owned.clear()

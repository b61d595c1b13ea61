# SPDX-License-Identifier: GPL-3.0-or-later
"""The layer view's draw handler and its state: which 3D Views show it, their frame times, the
GPU side (made on the first draw) or, where that failed, the CPU fallback and the reason."""

import time

import bpy

from .. import gather
from . import cpu_view, gpu_view, local_view

enabled_spaces = set()  # pointers of the spaces that show the layer view
frame_ms = {}  # space pointer -> last frame time of the layer view
handle = None  # the POST_VIEW draw handler, installed while any space shows the view
gpu_renderer = None  # gpu_view.Renderer, made on the first draw
gpu_error = None  # one clear message when the GPU path is unavailable
fallback_view = cpu_view.Fallback()
scene_generation = 0  # bumped by every depsgraph update: the fallback image is then redone


def is_enabled(space):
    return space is not None and space.as_pointer() in enabled_spaces


def frame_time_ms(space):
    return frame_ms.get(space.as_pointer()) if space is not None else None


def error_message():
    return gpu_error


def renderer():
    """The live GPU side (None before the first draw): tests read its counters."""
    return gpu_renderer


def fallback():
    return fallback_view


def sync_display(scene=None):
    """Keeps Blender's own drawing of the layers out of every 3D View that shows the layer view
    and gives it back to the others (``scene`` is accepted for the handlers' sake)."""
    local_view.sync(enabled_spaces)


def _draw_callback():
    """POST_VIEW draw handler of every 3D View; draws only where the view is on."""
    global gpu_renderer, gpu_error
    context = bpy.context
    space = context.space_data
    if space is None or space.as_pointer() not in enabled_spaces:
        return
    region = context.region
    if region is None or context.region_data is None or region.width < 1 or region.height < 1:
        return
    started = time.perf_counter()
    gpu = None
    saved = None
    try:
        import gpu

        saved = (
            gpu.state.blend_get(),
            gpu.state.depth_test_get(),
            gpu.state.depth_mask_get(),
            gpu.state.viewport_get(),
        )
        objects = gather.visible_layers(context.scene)
        if not objects:
            frame_ms[space.as_pointer()] = 0.0
            return
        if gpu_error is None and gpu_renderer is None:
            try:
                gpu_renderer = gpu_view.Renderer()
            except Exception as error:
                gpu_error = _describe(error)
                print(f"Strata layer view: {gpu_error}")
        if gpu_error is not None:
            if fallback_view.error is None:
                try:
                    fallback_view.draw(context, objects, region.width, region.height, scene_generation)
                except Exception as error:  # the CPU renderer refused the scene: say so, draw nothing
                    fallback_view.error = f"{type(error).__name__}: {error}"
                    print(f"Strata layer view fallback: {fallback_view.error}")
            frame_ms[space.as_pointer()] = (time.perf_counter() - started) * 1000.0
            return
        active = gpu.state.active_framebuffer_get()
        t = gpu_renderer.render(context, space.as_pointer(), objects, region.width, region.height)
        gpu.state.viewport_set(*saved[3])
        with active.bind():
            gpu_renderer.draw_over_viewport(t)
            gpu.state.viewport_set(*saved[3])
        # the frame time includes the GPU's work: wait for it by reading one composite pixel
        t["composite_fb"].read_color(0, 0, 1, 1, 4, 0, "FLOAT")
        frame_ms[space.as_pointer()] = (time.perf_counter() - started) * 1000.0
    except Exception as error:  # never break the viewport: say why once, fall back
        gpu_error = _describe(error)
        print(f"Strata layer view: {gpu_error}")
        _tag_redraw_all()
    finally:
        if gpu is not None and saved is not None:
            gpu.state.blend_set(saved[0])
            gpu.state.depth_test_set(saved[1])
            gpu.state.depth_mask_set(saved[2])
            gpu.state.face_culling_set("NONE")
            gpu.state.viewport_set(*saved[3])


def notes():
    """What the view leaves out of the layers it draws (gather.py's live-view rule: an unreadable
    map or RTI), one line per thing, for the panel."""
    if gpu_error is None:
        return gpu_renderer.notes() if gpu_renderer is not None else []
    return list(fallback_view.notes)


def _describe(error):
    from . import shaders

    if isinstance(error, shaders.ShaderError):
        return str(error)
    return f"the GPU layer view failed on this GPU ({type(error).__name__}: {error})"


def _ensure_handler():
    global handle
    if handle is None and enabled_spaces and not bpy.app.background:
        handle = bpy.types.SpaceView3D.draw_handler_add(_draw_callback, (), "WINDOW", "POST_VIEW")
    elif handle is not None and not enabled_spaces:
        bpy.types.SpaceView3D.draw_handler_remove(handle, "WINDOW")
        handle = None


def handler_installed():
    return handle is not None


def _tag_redraw_all():
    wm = bpy.context.window_manager
    if wm is None:
        return
    for window in wm.windows:
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                area.tag_redraw()


def set_enabled(space, enabled, scene=None):
    """Switches the layer view of one 3D View's space on or off."""
    global gpu_error
    key = space.as_pointer()
    if enabled:
        enabled_spaces.add(key)
        gpu_error = None  # a new try after a failure
        fallback_view.error = None
    else:
        enabled_spaces.discard(key)
        frame_ms.pop(key, None)
        if gpu_renderer is not None:
            gpu_renderer.targets.pop(key, None)
    _ensure_handler()
    sync_display(scene)
    _tag_redraw_all()


def disable_all(give_back=True):
    """Switches the view off everywhere; ``give_back``: the layers' own drawing returns to the
    3D Views (not when a file is being replaced by another)."""
    global gpu_renderer
    enabled_spaces.clear()
    frame_ms.clear()
    _ensure_handler()
    if give_back:
        sync_display()
    local_view.forget()
    gpu_renderer = None  # frees the GPU resources

"""Start and end of a script that needs Blender's real window (screenshots, redraw timings, the
viewport tests): scripts/figures.py, bench/bench_viewport.py and tests/viewport/runner.py.

    xvfb-run -a -s "-screen 0 1280x1024x24" blender --factory-startup --python SCRIPT -- ...

Such a script puts this folder on sys.path, defines its work as a timer function and ends with
``blender_window.start(name, work)``; the work ends Blender with ``exit_blender(code)``.
"""

import os
import sys
import time


def start(name, step):
    """Runs ``step`` from a timer once Blender's event loop is up (the window must exist and
    have drawn before anything can look at it); ``step`` returns the seconds until its next
    call, or None. In background mode there is no window: exits with 1 at once."""
    import bpy

    if bpy.app.background:
        print(f"{name}: needs a window (run it under xvfb-run without --background)")
        sys.exit(1)
    # scripts run before Blender decides to show its splash screen, which would cover the 3D View
    bpy.context.preferences.view.show_splash = False
    bpy.app.timers.register(step, first_interval=1.0)


def exit_blender(code):
    """Ends Blender with exit status ``code``, also from inside a timer (os._exit: a normal quit
    would ask to save the changed file)."""
    sys.stdout.flush()
    os._exit(code)


def largest_view3d():
    """(window, area, region) of the largest 3D View in the first window, and its main region."""
    import bpy

    window = bpy.context.window_manager.windows[0]
    area = max((a for a in window.screen.areas if a.type == "VIEW_3D"), key=lambda a: a.width * a.height)
    return window, area, next(r for r in area.regions if r.type == "WINDOW")


def redraw_ms(frames=1):
    """Mean wall time of ``frames`` redraws of the largest 3D View with buffer swap
    (wm.redraw_timer DRAW_SWAP), in ms; Mesa llvmpipe rasterizes inside the swap, so the time
    holds the rasterizer's work."""
    import bpy

    window, area, region = largest_view3d()
    with bpy.context.temp_override(window=window, area=area, region=region):
        start = time.perf_counter()
        bpy.ops.wm.redraw_timer(type="DRAW_SWAP", iterations=frames)
    return (time.perf_counter() - start) * 1000.0 / frames


def set_layer_view(on):
    """Turns Strata's layer view on or off in the largest 3D View (its toggle operator)."""
    import bpy

    viewport = sys.modules["strata.viewport"]
    window, area, region = largest_view3d()
    if viewport.is_enabled(area.spaces.active) != on:
        with bpy.context.temp_override(window=window, area=area, region=region):
            bpy.ops.strata.layer_view_toggle()


def strata_in_full_view(build_dir):
    """Enables the Strata add-on staged in ``build_dir`` and makes the largest 3D View fill the
    window without panels (about 1024 x 1024 with --window-geometry 0 0 1024 1024); returns
    what a benchmark records of the run: Blender's version, the GPU and the region's size."""
    import addon_utils
    import bpy
    import gpu

    sys.path.insert(0, os.path.abspath(build_dir))
    if addon_utils.enable("strata", default_set=True) is None:
        raise RuntimeError("the strata add-on failed to enable")
    window, area, region = largest_view3d()
    with bpy.context.temp_override(window=window, area=area, region=region):
        bpy.ops.screen.screen_full_area(use_hide_panels=True)
    _window, _area, region = largest_view3d()
    return {"blender": bpy.app.version_string, "gpu": f"{gpu.platform.renderer_get()} / {gpu.platform.version_get()}",
            "region": [region.width, region.height]}

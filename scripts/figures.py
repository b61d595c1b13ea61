"""Regenerates docs/figures/ from the sample artifact (the README's `make figures`).

    xvfb-run -a -s "-screen 0 1280x1024x24" blender --factory-startup --python scripts/figures.py -- \
        [--build build] [--out docs/figures] [--size 768]

Runs in a real Blender window (screenshots need one): the paper's Figures 1-3 and Figure 6 (the
Measure shading) and Figure 7 (Section View) from the native renderer, Figure 4 (the print preview with its stepped
transparent window, in Blender's own Material Preview), screenshots of the Strata tab with the
live layer view on and of the print export's folder browser (File > Export > Strata Transparent
Print). The Figure 5
plots come from BENCHMARKS.md through scripts/plot_benchmarks.py (run by `make figures`).
Every step is driven from a timer, so Blender draws between steps as it would for a user.
"""

import argparse
import os
import subprocess
import sys
import tempfile
import traceback

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import blender_window  # noqa: E402


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="figures.py")
    parser.add_argument("--build", default="build")
    parser.add_argument("--out", default=os.path.join("docs", "figures"))
    parser.add_argument("--size", type=int, default=768)
    return parser.parse_args(argv)


ARGS = parse_args()
OUT = os.path.abspath(ARGS.out)
PANEL_DRAWS = []  # filled by a wrapper around the Strata panel's draw(): tells us the tab is shown


def frame_camera_view():
    """The 3D View looks from the scene camera's position at the vessel (no camera frame)."""
    import bpy
    from mathutils import Vector

    _window, area, _region = blender_window.largest_view3d()
    r3d = area.spaces.active.region_3d
    camera = bpy.context.scene.camera
    r3d.view_perspective = "PERSP"
    r3d.view_rotation = camera.matrix_world.to_quaternion()
    target = Vector((0.0, 0.0, 0.33))
    r3d.view_location = target
    r3d.view_distance = (camera.location - target).length * 0.95


def redraw(times=2):
    import bpy

    bpy.ops.wm.redraw_timer(type="DRAW_WIN_SWAP", iterations=times)


def screenshot_window(name):
    import bpy

    window, _area, _region = blender_window.largest_view3d()
    path = os.path.join(OUT, name)
    with bpy.context.temp_override(window=window):
        bpy.ops.screen.screenshot(filepath=path)
    return path


def screenshot_view(name):
    import bpy

    window, area, _region = blender_window.largest_view3d()
    path = os.path.join(OUT, name)
    with bpy.context.temp_override(window=window, area=area):
        bpy.ops.screen.screenshot_area(filepath=path)
    return path


def setup():
    import addon_utils
    import bpy

    sys.path.insert(0, os.path.abspath(ARGS.build))
    if addon_utils.enable("strata", default_set=True) is None:
        raise RuntimeError("the strata add-on failed to enable")
    import demo

    os.makedirs(OUT, exist_ok=True)
    demo.build_sample_scene(bpy)
    panel = bpy.types.STRATA_PT_main
    original = panel.draw

    def draw(self, context):
        PANEL_DRAWS.append(1)
        original(self, context)

    panel.draw = draw
    bpy.context.scene.camera.hide_set(True)  # the view stands where the camera is
    _window, area, _region = blender_window.largest_view3d()
    area.spaces.active.show_region_ui = True
    frame_camera_view()


def renders():
    import bpy
    from strata import render

    for path in render.render_figures(bpy.context, OUT, width=ARGS.size, height=ARGS.size):
        print(f"figures: wrote {path}")
    from strata import measure_ops

    path = measure_ops.render_measure_figure(bpy.context, os.path.join(OUT, "figure6_thickness.png"),
                                             width=ARGS.size, height=ARGS.size)
    print(f"figures: wrote {path}")


def click_strata_tab():
    """Clicks the sidebar's tabs from the bottom up until the Strata panel draws (Blender 3.4
    has no API to pick a sidebar tab)."""
    window, area, _region = blender_window.largest_view3d()
    sidebar = next(r for r in area.regions if r.type == "UI")
    x = sidebar.x + sidebar.width - 8
    top = window.height - (sidebar.y + sidebar.height)
    for offset in range(30, 400, 14):
        PANEL_DRAWS.clear()
        subprocess.run(["xdotool", "mousemove", str(x), str(top + offset), "click", "1"], check=True)
        yield 0.3
        redraw(1)
        if PANEL_DRAWS:
            subprocess.run(["xdotool", "mousemove", str(window.width // 3), str(window.height // 2)], check=True)
            return
    raise RuntimeError("could not find the Strata tab in the sidebar")


def layer_view_on():
    import bpy

    window, area, region = blender_window.largest_view3d()
    with bpy.context.temp_override(window=window, area=area, region=region):
        bpy.ops.strata.layer_view_toggle()
    redraw(3)


def screenshots_layer_view():
    import bpy

    settings = bpy.context.scene.strata
    layers = [o for o in bpy.context.scene.objects if o.type == "MESH" and o.strata.is_layer]
    layers[1].strata.highlight = True
    layers[1].strata.tint_strength = 0.6
    settings.v_alpha = 0.75
    redraw(3)
    print(f"figures: wrote {screenshot_window('screen_strata_tab.png')}")
    print(f"figures: wrote {screenshot_view('screen_layer_view.png')}")
    settings.view_mode = "ALPHA_BLEND"
    redraw(3)
    print(f"figures: wrote {screenshot_view('screen_alpha_blend.png')}")
    settings.view_mode = "LAYERS"


def section_drawing():
    """The vessel sawn in half through its axis (the front half removed) as the section drawing."""
    import math

    import bpy

    bpy.ops.strata.add_section()
    plane = bpy.context.active_object
    plane.rotation_euler = (math.pi / 2, 0.0, 0.0)  # its +Z points to -Y: the front half goes
    bpy.context.view_layer.update()
    path = os.path.join(OUT, "section_vessel.svg")
    bpy.ops.strata.export_section(filepath=path)
    os.remove(os.path.join(OUT, "section_vessel.json"))
    print(f"figures: wrote {path}")
    print(f"figures: wrote {section_view()}")
    bpy.data.objects.remove(plane)  # the other figures do not show it


def section_view():
    """Figure 7: the same cut in Render Layer View with Section View on, from the camera: each
    layer's band capped in its tint, the remaining surfaces in PBR with every layer highlighted."""
    import bpy
    from strata import bridge, render

    settings = bpy.context.scene.strata
    layers = bridge.layer_objects(bpy.context.scene)
    saved_scene = (settings.use_section, settings.shading)
    saved = [o.strata.highlight for o in layers]
    settings.use_section, settings.shading = True, "PBR"
    for obj in layers:
        obj.strata.highlight = True
    try:
        _image, written = render.render_to_image(bpy.context, filepath=os.path.join(OUT, "figure7_section_view.png"),
                                                 width=ARGS.size, height=ARGS.size)
    finally:
        settings.use_section, settings.shading = saved_scene
        for obj, highlight in zip(layers, saved):
            obj.strata.highlight = highlight
    return written


def print_preview():
    import bpy

    window, area, region = blender_window.largest_view3d()
    with bpy.context.temp_override(window=window, area=area, region=region):
        bpy.ops.strata.layer_view_toggle()  # off: Blender draws the preview objects itself
    folder = tempfile.mkdtemp(prefix="strata_figures_print_")
    bpy.ops.strata.export_print(directory=folder)
    bpy.ops.strata.preview_print(directory=folder)  # hides the layers and windows, Material Preview
    for obj in bpy.context.scene.objects:
        if obj.type == "EMPTY":
            obj.hide_set(True)
    space = area.spaces.active
    space.shading.type = "MATERIAL"
    space.overlay.show_overlays = False
    space.show_region_ui = False
    frame_camera_view()
    yield 1.0
    redraw(4)  # Material Preview compiles its shaders on the first draws
    yield 1.0
    redraw(2)
    print(f"figures: wrote {screenshot_view('figure4_print_preview.png')}")


def export_browser():
    """File > Export > Strata Transparent Print: the folder browser that opens in the last export's
    folder (the one print_preview() wrote), with the export's options and its button. Cropped to
    the listing, the options and the buttons: the path bar and the Recent list would show this
    machine's temporary folders."""
    import bpy

    window, area, region = blender_window.largest_view3d()
    with bpy.context.temp_override(window=window, area=area, region=region):
        bpy.ops.strata.export_print("INVOKE_DEFAULT")
    for _ in range(4):  # the browser opens in a window of its own, adds its regions and lists the folder
        yield 1.0
    browser = next(w for w in bpy.context.window_manager.windows
                   if any(a.type == "FILE_BROWSER" for a in w.screen.areas))
    browser_area = next(a for a in browser.screen.areas if a.type == "FILE_BROWSER")
    regions = {r.type: r for r in browser_area.regions}
    with tempfile.TemporaryDirectory(prefix="strata_figures_") as folder:
        whole = os.path.join(folder, "browser.png")
        with bpy.context.temp_override(window=browser):
            bpy.ops.wm.redraw_timer(type="DRAW_WIN_SWAP", iterations=2)
            bpy.ops.screen.screenshot(filepath=whole)
        x0 = regions["TOOLS"].width  # right of the sidebar (Volumes, System, Bookmarks, Recent)
        y1 = regions["UI"].y  # below the path bar
        path = crop_png(whole, "screen_export_browser.png", x0, 0, browser.width, y1)
    print(f"figures: wrote {path}")
    with bpy.context.temp_override(window=browser, area=browser_area):
        bpy.ops.file.cancel()
    yield 0.5


def crop_png(source, name, x0, y0, x1, y1):
    """docs/figures/<name>: the part [x0, x1) x [y0, y1) (pixels from the bottom left) of a PNG."""
    from array import array

    import bpy

    image = bpy.data.images.load(source, check_existing=False)
    width, height = image.size
    pixels = array("f", [0.0]) * (width * height * 4)
    image.pixels.foreach_get(pixels)
    bpy.data.images.remove(image)
    x1, y1 = min(x1, width), min(y1, height)
    cropped = array("f")
    for y in range(y0, y1):
        cropped.extend(pixels[(y * width + x0) * 4 : (y * width + x1) * 4])
    out = bpy.data.images.new("strata crop", width=x1 - x0, height=y1 - y0, alpha=True)
    out.pixels.foreach_set(cropped)
    path = os.path.join(OUT, name)
    out.filepath_raw = path
    out.file_format = "PNG"
    out.save()
    bpy.data.images.remove(out)
    return path


def steps():
    setup()
    yield 1.0
    renders()
    section_drawing()
    yield 0.5
    yield from click_strata_tab()
    layer_view_on()
    yield 0.5
    screenshots_layer_view()
    yield 0.5
    yield from print_preview()
    yield from export_browser()


RUNNING = steps()


def tick():
    try:
        return next(RUNNING)
    except StopIteration:
        print("figures: done")
        blender_window.exit_blender(0)
    except Exception:
        traceback.print_exc()
        blender_window.exit_blender(1)


blender_window.start("figures", tick)

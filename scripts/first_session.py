"""The README's first session, click by click, with real input events (xdotool) in a real
Blender window, from the default startup scene; asserts on the state and the screen after each
step and writes a screenshot of each (tests/viewport/test_first_session.py runs it; with
``--out docs/figures`` it makes the guide's screenshots).

    xvfb-run -a -s "-screen 0 1280x1024x24" blender --factory-startup --python scripts/first_session.py -- \
        [--build build] [--out DIR] [--results FILE]

Buttons are found the way a user finds them, by looking, here by hovering: Ctrl+C over an
operator button copies its Python command, Ctrl+Shift+C over a property copies its data path,
so a scan down the sidebar finds each button wherever the layout put it. Every click, key and
typed value is an X event; only the two things Blender 3.4 has no event-free way to report are
read from Python: the state the assertions check, and where the sidebar's region is.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
import traceback

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import blender_window  # noqa: E402


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="first_session.py")
    parser.add_argument("--build", default="build")
    parser.add_argument("--out", default=os.path.join("out", "first-session"))
    parser.add_argument("--results", default=None)
    return parser.parse_args(argv)


ARGS = parse_args()
OUT = os.path.abspath(ARGS.out)
PANEL_DRAWS = []  # the Strata panel's draw() appends here: tells us its tab is shown
STEPS = []  # (step, seconds) of the steps done


class SessionError(AssertionError):
    pass


def check(condition, message):
    if not condition:
        raise SessionError(message)


def xdo(*args):
    subprocess.run(["xdotool", *map(str, args)], check=True)


# --- where things are


def view3d():
    return blender_window.largest_view3d()


def sidebar():
    _window, area, _region = view3d()
    return next(r for r in area.regions if r.type == "UI")


def linear_to_srgb(c):
    return 12.92 * c if c <= 0.0031308 else 1.055 * c ** (1 / 2.4) - 0.055


def layer_list_swatches(path, layers):
    """Where the layer list draws each layer's tint swatch in the window screenshot at ``path``:
    per layer, (x of the left edge, width, y of the row) of the narrowest run of its tint's sRGB
    colour in the sidebar (the list's swatch; the layer box's Tint field is wider), in the
    sidebar's own pixels, bottom-left origin; None where no run of it is drawn."""
    import bpy

    region = sidebar()
    image = bpy.data.images.load(path, check_existing=False)
    try:
        width, _height = image.size
        pixels = image.pixels[:]
    finally:
        bpy.data.images.remove(image)
    found = []
    for obj in layers:
        wanted = [linear_to_srgb(c) for c in obj.strata.tint]
        best = None
        for y in range(region.height):
            row = (region.y + y) * width + region.x
            x = 0
            while x < region.width:
                start = x
                while x < region.width and all(abs(pixels[(row + x) * 4 + c] - wanted[c]) < 0.02 for c in range(3)):
                    x += 1
                if x - start >= 4 and (best is None or x - start < best[1]):
                    best = (start, x - start, y)
                x += 1
        found.append(best)
    return found


def screen_point(region, x, y):
    """Screen coordinates (top-left origin, the window at the screen's origin) of a point given
    in ``region``'s own coordinates (bottom-left origin)."""
    window = view3d()[0]
    return region.x + x, window.height - (region.y + y)


def clipboard():
    import bpy

    return bpy.context.window_manager.clipboard


def probe(x, y, keys):
    """What Blender copies for the button under (x, y) (screen coordinates) when ``keys`` are
    pressed: the Python command of an operator button (Ctrl+C), a property's data path
    (Ctrl+Shift+C)."""
    import bpy

    bpy.context.window_manager.clipboard = ""
    xdo("mousemove", x, y, "key", keys)
    yield 0.05
    return clipboard()


def probe_slowly(x, y, keys):
    """probe(), waiting until Blender has handled the keys: a busy Blender may handle them only
    after the next timer call, so a fast probe's answer can belong to the point before."""
    import bpy

    yield 1.0  # the fast probes' late answers are in first
    bpy.context.window_manager.clipboard = ""
    xdo("mousemove", x, y)
    yield 0.3
    xdo("key", keys)
    for _ in range(20):
        yield 0.1
        if clipboard():
            break
    return clipboard()


def find(wanted, keys="ctrl+c", fraction=0.5):
    """Scans the sidebar from the top at ``fraction`` of its width for the first button whose
    copied text starts with ``wanted``; returns its screen point. Scrolls down when it is not in
    sight, and when the end is reached starts again from the top (a button above the part in
    sight: the Strata tab is taller than the sidebar)."""
    for scroll in range(7):
        if scroll == 3:
            yield from scroll_sidebar_to_top()
        region = sidebar()
        x, top = screen_point(region, int(region.width * fraction), region.height)
        bottom = top + region.height
        answered = False
        for y in range(top + 6, bottom - 4, 12):
            text = yield from probe(x, y, keys)
            answered = answered or bool(text)
            if text.startswith(wanted):
                # the answer may be late, from a point above: confirm, from the top down
                for candidate in (y - 24, y - 12, y, y + 12):
                    text = yield from probe_slowly(x, candidate + 3, keys)
                    if text.startswith(wanted):
                        return x, candidate + 3  # a little below the hit: inside the button, not on its edge
        if not answered:
            # a Blender this busy answered none of the fast probes in time: scan again, slowly
            for y in range(top + 9, bottom - 4, 12):
                text = yield from probe_slowly(x, y, keys)
                if text.startswith(wanted):
                    return x, y
        xdo("mousemove", x, top + region.height // 2)
        for _ in range(12):
            xdo("click", 5)  # the mouse wheel: scroll the sidebar down
        yield 0.3
    raise SessionError(f"no button copying '{wanted}' in the sidebar")


def scroll_sidebar_to_top():
    region = sidebar()
    x, top = screen_point(region, region.width // 2, region.height // 2)
    xdo("mousemove", x, top, "key", "Home")  # Home over a sidebar resets its scrolling
    for _ in range(40):
        xdo("click", 4)
    yield 1.0  # a busy Blender takes a while for 40 wheel steps: let the sidebar settle
    redraw(1)


def click(point, wait=0.5):
    xdo("mousemove", *point)
    yield 0.4  # the button under the pointer becomes active first, as when a user aims
    xdo("click", "1")
    yield wait


def type_into(point, text):
    """Double-click a number or text field (it starts editing), replace its text, Enter."""
    xdo("mousemove", *point)
    yield 0.4
    xdo("click", "--repeat", "2", "--delay", "80", "1")
    yield 0.5
    xdo("key", "ctrl+a", "BackSpace")
    xdo("type", "--delay", "20", text)
    xdo("key", "Return")
    yield 0.5


def set_field(path, text, done, message, fraction=0.7, top=False):
    """Types ``text`` into the sidebar field whose data path is ``path`` until ``done()``; a busy
    Blender may still be scrolling the sidebar when the field is aimed at, so it aims again."""
    for _attempt in range(3):
        if top:
            yield from scroll_sidebar_to_top()
        point = yield from find(path, keys="ctrl+shift+c", fraction=fraction)
        yield from type_into(point, text)
        started = time.monotonic()
        while time.monotonic() - started < 10:
            if done():
                return
            yield 0.5
        xdo("key", "Escape")  # whatever field the typing ended in stops editing
        yield 0.5
    raise SessionError(message)


def key_over_view(keys, wait=0.5):
    _window, _area, region = view3d()
    xdo("mousemove", *screen_point(region, region.width // 2, region.height // 2), "key", keys)
    yield wait


def redraw(times=1):
    import bpy

    bpy.ops.wm.redraw_timer(type="DRAW_WIN_SWAP", iterations=times)


def screenshot(name):
    """The whole window, as the user sees it (docs/figures/ uses these)."""
    import bpy

    redraw(1)
    path = os.path.join(OUT, name)
    with bpy.context.temp_override(window=view3d()[0]):
        bpy.ops.screen.screenshot(filepath=path)
    return path


def view_pixels():
    """The 3D View's main region as drawn now: a screenshot of its area, read back."""
    import bpy

    window, area, _region = view3d()
    path = os.path.join(OUT, "_view.png")
    redraw(1)
    with bpy.context.temp_override(window=window, area=area):
        bpy.ops.screen.screenshot_area(filepath=path)
    image = bpy.data.images.load(path, check_existing=False)
    try:
        return image.pixels[:]
    finally:
        bpy.data.images.remove(image)
        os.remove(path)


def changed(before, after, share=0.02):
    """Whether at least ``share`` of the pixels changed visibly."""
    step = 4 * 7  # every 7th pixel is plenty
    pixels = range(0, min(len(before), len(after)), step)
    differ = sum(1 for i in pixels if abs(before[i] - after[i]) + abs(before[i + 1] - after[i + 1]) > 0.08)
    return len(before) == len(after) and differ > share * len(pixels)


def wait_for(condition, seconds, message):
    started = time.monotonic()
    while not condition():
        check(time.monotonic() - started < seconds, message)
        yield 0.5


# --- the session


def undo_redo(undone, redone, what):
    """Ctrl+Z over the 3D View takes the last step back (``undone()`` becomes true), Ctrl+Shift+Z
    gives it again (``redone()``). Undo replaces the objects: the checks look them up by name."""
    yield from key_over_view("ctrl+z", wait=1.0)
    yield from wait_for(undone, 20, f"Ctrl+Z takes back {what}")
    yield from key_over_view("ctrl+shift+z", wait=1.0)
    yield from wait_for(redone, 20, f"Ctrl+Shift+Z gives {what} again")


def strata(name):
    return sys.modules[f"strata.{name}"]


def layers():
    import bpy

    return strata("bridge").layer_objects(bpy.context.scene)


def open_strata_tab():
    """Clicks the sidebar's tabs from the top down until the Strata panel draws (Blender 3.4 has
    no API to pick a sidebar tab)."""
    region = sidebar()
    x, top = screen_point(region, region.width - 8, region.height)
    for offset in range(30, 400, 14):
        PANEL_DRAWS.clear()
        xdo("mousemove", x, top + offset, "click", "1")
        yield 0.3
        redraw(1)
        if PANEL_DRAWS:
            return
    raise SessionError("could not find the Strata tab in the sidebar")


def session():
    import bpy

    check("Cube" in bpy.context.scene.objects, "the session starts from the default startup bpy.context.scene (its Cube)")
    window, area, region = view3d()
    # the sidebar (N over the 3D View) and its Strata tab
    yield from key_over_view("n")
    yield from open_strata_tab()
    screenshot("session_00_strata_tab.png")
    yield "start"

    # 1. Add Sample: the vessel replaces the untouched default Cube, selected and framed
    before = view_pixels()
    point = yield from find("bpy.ops.strata.add_sample_artifact(kind='VESSEL')")
    yield from click(point, wait=1.5)
    yield from wait_for(lambda: "Cube" not in bpy.context.scene.objects, 30, "the sample replaced the untouched default Cube")
    selected = sorted(o.name for o in bpy.context.view_layer.objects.selected)
    check(selected == ["Clay Core", "Coating", "Painted Surface"], f"the sample is the selection: {selected}")
    check(changed(before, view_pixels()), "the 3D View shows the sample")
    path = screenshot("session_01_add_sample.png")
    # the layer list reads at a glance: each row's tint is a small swatch at its right end, so the
    # index, the name (most of the row) and the star come first, rows outermost first
    listed = strata("bridge").layer_objects(bpy.context.scene)
    swatches = layer_list_swatches(path, listed)
    width = sidebar().width
    for obj, swatch in zip(listed, swatches):
        check(swatch is not None, f"the layer list shows {obj.name}'s tint swatch")
        x, w, _y = swatch
        check(w <= 0.12 * width, f"{obj.name}'s swatch is small: {w} px of the {width} px sidebar")
        check(x >= 0.6 * width, f"{obj.name}'s swatch is at the row's right end ({x} px from the left of {width})")
    rows = [swatch[2] for swatch in swatches]
    check(rows == sorted(rows, reverse=True) and len(set(rows)) == len(rows), f"one row per layer, outermost on top: {rows}")
    sample = ("Painted Surface", "Coating", "Clay Core")
    yield from undo_redo(lambda: "Cube" in bpy.context.scene.objects and "Coating" not in bpy.context.scene.objects,
                         lambda: all(n in bpy.context.scene.objects for n in sample)
                         and "Cube" not in bpy.context.scene.objects, "Add Sample")
    yield "add sample"

    # 2. Make Layers: exactly the three layers of the sample
    point = yield from find("bpy.ops.strata.make_layers(")
    yield from click(point)
    # from a click its nesting tests run on a worker thread, behind Blender's progress bar
    yield from wait_for(lambda: not any(t.name == "strata-make-layers" for t in threading.enumerate()), 20,
                        "Make Layers' worker ends")
    yield from wait_for(lambda: bpy.ops.strata.make_layers.poll(), 5, "Make Layers stays available")
    check([o.name for o in layers()] == ["Painted Surface", "Coating", "Clay Core"],
          f"three layers, outermost first: {[o.name for o in layers()]}")
    # the sample's meshes are its layers already, so Make Layers on them changes nothing: Ctrl+Z
    # takes back that one step and leaves the sample and its three layers (not Add Sample too)
    three = lambda: [o.name for o in layers()] == ["Painted Surface", "Coating", "Clay Core"]
    yield from undo_redo(three, three, "Make Layers")
    yield "make layers"

    # 3. Layer View: on in this 3D View only
    before = view_pixels()
    point = yield from find("bpy.ops.strata.layer_view_toggle(")
    yield from click(point, wait=1.5)
    space = area.spaces.active
    yield from wait_for(lambda: strata("viewport").is_enabled(space), 20, "the layer view is on")
    check(space.local_view is not None, "Blender's own drawing of the layers is left out of this 3D View")
    check(not any(o.hide_get() for o in layers()), "the objects stay visible for the outliner and renders")
    check(changed(before, view_pixels()), "the 3D View shows the layer view")
    screenshot("session_02_layer_view.png")
    yield "layer view"

    # 4. pick row 2 of the list (Coating): it becomes the active object, its settings show
    yield from scroll_sidebar_to_top()
    point = yield from find("Coating", fraction=0.35)
    yield from click(point)
    yield from wait_for(lambda: bpy.context.view_layer.objects.active.name == "Coating", 20, "the row picks its layer")
    active = bpy.context.view_layer.objects.active
    check(active is not None and active.name == "Coating", f"the row picks its layer: {active and active.name}")
    check(strata("ui").listed_layer(bpy.context).name == "Coating", "the box shows the picked layer")
    yield "pick row 2"

    # 5. star it, in its row; Ctrl+Z takes it back, Ctrl+Shift+Z gives it again
    star = None
    region = sidebar()
    row_y = point[1]
    # the star is the operator button of that row (Ctrl+C copies its command): one undo step of
    # its own, named Highlight Layer
    for step in range(40, 96, 2):
        x = screen_point(region, int(region.width * step / 100), 0)[0]
        text = yield from probe(x, row_y, "ctrl+c")
        if text.startswith("bpy.ops.strata.highlight_layer("):
            star = (x, row_y)
            break
    check(star is not None, "the row shows the star")
    check("Coating" in text, f"the star of row 2 stars Coating: {text}")
    yield from click(star)
    yield from wait_for(lambda: bpy.context.scene.objects["Coating"].strata.highlight, 20, "the star highlights the layer")
    check(not bpy.context.scene.objects["Clay Core"].strata.highlight, "only the starred layer is highlighted")
    yield from undo_redo(lambda: not bpy.context.scene.objects["Coating"].strata.highlight,
                         lambda: bpy.context.scene.objects["Coating"].strata.highlight, "the star")
    yield "star"

    # 6. v_alpha towards 1: the highlighted layer dominates
    before = view_pixels()
    yield from set_field("strata.v_alpha", "0.8", lambda: abs(bpy.context.scene.strata.v_alpha - 0.8) < 1e-6,
                         "v_alpha typed")
    check(changed(before, view_pixels(), share=0.005), "the layer view changed with v_alpha")
    yield from undo_redo(lambda: abs(bpy.context.scene.strata.v_alpha - 0.8) > 1e-3,
                         lambda: abs(bpy.context.scene.strata.v_alpha - 0.8) < 1e-6, "v_alpha")
    yield "v_alpha"

    # 7. the picked layer's Tint Strength
    before = view_pixels()
    # its Strength slider is the row under Tint. That slider does not answer Ctrl+Shift+C in this
    # window once the other sub-panels are in the tab (the rows around it do; the cause is not
    # known), so the field is aimed at one row below the Tint field that does answer
    typed = lambda: abs(bpy.context.scene.objects["Coating"].strata.tint_strength - 0.6) < 1e-6
    yield from scroll_sidebar_to_top()
    x, y = yield from find("strata.tint", keys="ctrl+shift+c", fraction=0.7)
    for below in (24, 20, 28, 16, 32):
        yield from type_into((x, y + below), "0.6")
        if typed():
            break
        xdo("key", "Escape")
        yield 0.5
    check(typed(), "Tint Strength typed")
    check(changed(before, view_pixels(), share=0.005), "the layer view shows the tint")
    screenshot("session_03_highlight_tint.png")
    yield from undo_redo(lambda: not typed(), typed, "Tint Strength")
    yield "tint strength"

    # 8. Add Window
    point = yield from find("bpy.ops.strata.add_window(")
    yield from click(point)
    windows = lambda: len(strata("bridge").window_objects(bpy.context.scene))
    yield from wait_for(lambda: windows() == 1, 20, "one window added")
    yield from undo_redo(lambda: windows() == 0, lambda: windows() == 1, "Add Window")
    yield "add window"

    # 9. Export into the default Folder, //print/ next to the .blend: the file is saved first
    # (the same as Ctrl+S; its file browser is Blender's own, not Strata's)
    folder = tempfile.mkdtemp(prefix="strata_session_")
    path = os.path.join(folder, "first_session.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    folder = os.path.join(folder, "print")
    check(bpy.context.scene.strata.export_dir == "//print/", "the default export folder")
    point = yield from find("bpy.ops.strata.export_print(quick=True")  # Quick Export: no folder browser
    yield from click(point)
    yield from wait_for(lambda: os.path.isfile(os.path.join(folder, "report.json")), 120, "the export wrote report.json")
    yield 1.0
    for name in ("artifact.obj", "artifact.3mf"):
        check(os.path.isfile(os.path.join(folder, name)), f"the export wrote {name}")
    yield "export"

    # 10. Preview Print: the print as it will be printed; one more click gives everything back
    point = yield from find("bpy.ops.strata.preview_print(")
    yield from click(point, wait=2.0)
    export = strata("export")
    yield from wait_for(lambda: export.preview_is_on(bpy.context.scene), 60, "the preview is loaded")
    check(not strata("viewport").is_enabled(space), "the layer view is off for the preview")
    check(all(o.hide_get() for o in layers()), "the layers are hidden for the preview")
    check(space.shading.type == "MATERIAL", "Material Preview shows the texture and its alpha")
    yield 2.0  # Material Preview compiles its shaders on the first draws
    screenshot("session_04_preview_print.png")
    point = yield from find("bpy.ops.strata.preview_print(")
    yield from click(point, wait=1.5)
    yield from wait_for(lambda: not export.preview_is_on(bpy.context.scene), 60, "the second click ends the preview")
    check(strata("viewport").is_enabled(space), "the layer view is back")
    check(space.shading.type == "SOLID" and not any(o.hide_get() for o in layers()), "shading and layers back")
    yield "preview print"

    # 11. Validate
    yield from scroll_sidebar_to_top()
    point = yield from find("bpy.ops.strata.validate_layers(")
    yield from click(point)
    validation = strata("validation")
    yield from wait_for(lambda: validation.last_report(bpy.context.scene) is not None, 120, "the validation report")
    report = validation.last_report(bpy.context.scene)
    check(len(report["layers"]) == 3, "three layers validated")
    screenshot("session_05_validate.png")
    yield from undo_redo(lambda: validation.last_report(bpy.context.scene) is None,
                         lambda: validation.last_report(bpy.context.scene) is not None, "the validation report")
    yield "validate"

    # 12. Render Camera: the image opens the way F12 opens a render
    point = yield from find("bpy.ops.strata.render_layer_view(", fraction=0.3)
    yield from click(point)
    image_name = strata("render").IMAGE_NAME

    def shown():
        return any(a.type == "IMAGE_EDITOR" and a.spaces.active.image is not None
                   and a.spaces.active.image.name == image_name
                   for w in bpy.context.window_manager.windows for a in w.screen.areas)

    yield from wait_for(shown, 120, "an Image Editor shows the render")
    render_window = next(w for w in bpy.context.window_manager.windows if w != window)
    with bpy.context.temp_override(window=render_window):
        bpy.ops.screen.screenshot(filepath=os.path.join(OUT, "session_06_render.png"))
    # Esc over the render window closes it, as after F12 (its X window is found by its title);
    # before that, Ctrl+Z there takes the render back (its image goes) and Ctrl+Shift+Z gives it again
    found = subprocess.run(["xdotool", "search", "--onlyvisible", "--name", "Blender Render"],
                           capture_output=True, text=True)
    for xid in found.stdout.split()[:1]:
        xdo("mousemove", "--window", xid, render_window.width // 2, render_window.height // 2)
        yield 0.4
        xdo("key", "ctrl+z")
        yield from wait_for(lambda: image_name not in bpy.data.images, 20, "Ctrl+Z takes back the render")
        xdo("key", "ctrl+shift+z")
        yield from wait_for(lambda: image_name in bpy.data.images, 20, "Ctrl+Shift+Z gives the render again")
    for xid in found.stdout.split():
        xdo("mousemove", "--window", xid, render_window.width // 2, render_window.height // 2)
        yield 0.4
        xdo("key", "Escape")
        yield 1.0
    yield from wait_for(lambda: len(bpy.context.window_manager.windows) == 1, 10, "Esc closes the render window")
    # without a window manager the keyboard focus does not go back by itself
    for xid in subprocess.run(["xdotool", "search", "--onlyvisible", "--name", "Blender"],
                              capture_output=True, text=True).stdout.split():
        subprocess.run(["xdotool", "windowfocus", xid], check=False)
    xdo("mousemove", *screen_point(sidebar(), sidebar().width // 2, sidebar().height // 2))
    yield 0.5
    yield "render"

    # 13. save with the view on, and open the file in a Blender without Strata
    bpy.ops.wm.save_mainfile(filepath=path)
    check(strata("viewport").is_enabled(space) and space.local_view is not None, "the view stays on after saving")
    probe_script = (
        "import bpy, sys; bpy.ops.wm.open_mainfile(filepath=sys.argv[-1]); "
        "meshes = [o for o in bpy.data.objects if o.type == 'MESH']; "
        "views = [a.spaces.active for s in bpy.data.screens for a in s.areas if a.type == 'VIEW_3D']; "
        "print('RAW', len(meshes), sum(o.hide_get() for o in meshes), sum(v.local_view is not None for v in views))"
    )
    result = subprocess.run([bpy.app.binary_path, "--background", "--factory-startup", "--python-expr",
                             probe_script, "--", path], capture_output=True, text=True, timeout=300)
    line = next((l for l in result.stdout.splitlines() if l.startswith("RAW")), "")
    check(line == "RAW 3 0 0", f"reopened without Strata: 3 meshes, none hidden, no local view ({line!r})")
    yield "save and reopen"


def setup():
    import addon_utils
    import bpy

    sys.path.insert(0, os.path.abspath(ARGS.build))
    if addon_utils.enable("strata", default_set=True) is None:
        raise RuntimeError("the strata add-on failed to enable")
    os.makedirs(OUT, exist_ok=True)
    panel = bpy.types.STRATA_PT_main
    original = panel.draw

    def draw(self, context):
        PANEL_DRAWS.append(1)
        original(self, context)

    panel.draw = draw


def run():
    setup()
    started = time.monotonic()
    steps = session()
    value = None
    while True:
        try:
            value = next(steps)
        except StopIteration:  # the session is done (a generator may not let StopIteration out)
            return
        if isinstance(value, str):
            STEPS.append((value, round(time.monotonic() - started, 1)))
            print(f"first session: {value} ok ({STEPS[-1][1]} s)", flush=True)
            continue
        yield value


RUNNING = run()


def finish(code, error=None):
    if error is not None:
        try:  # what the window showed when the step failed
            screenshot("_failed.png")
        except Exception:  # noqa: BLE001 (the error itself is what counts)
            pass
    if ARGS.results:
        with open(ARGS.results, "w", encoding="utf-8") as handle:
            json.dump({"ok": code == 0, "steps": STEPS, "error": error}, handle, indent=1)
    blender_window.exit_blender(code)


def tick():
    try:
        return next(RUNNING)
    except StopIteration:
        print("first session: done", flush=True)
        finish(0)
    except Exception as error:
        traceback.print_exc()
        finish(1, f"{type(error).__name__}: {error}")


blender_window.start("first session", tick)

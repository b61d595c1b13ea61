"""Drag Light as a user does it, and Ctrl+Z after it: a click on the hemisphere drawn over the 3D
View sets the RTI light to the clicked direction and finishes, and Edit > Undo gives back the
light from before (Drag Light is the one data-changing operator that only a real mouse drives,
so tests/viewport/test_undo.py cannot call it).

The mouse is moved and clicked with xdotool (as scripts/figures.py clicks the sidebar), and the
modal operator only sees those events from Blender's event loop, so the steps run in a second
Blender (same display) from a timer that returns to the loop between them."""

import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import bpy

STEPS = r'''
import math, os, subprocess, sys, bpy, addon_utils
from array import array
sys.path.insert(0, os.environ["STRATA_BUILD_DIR"])
addon_utils.enable("strata", default_set=True)
from strata import _strata
folder = sys.argv[sys.argv.index("--") + 1]
state = {"step": 0}
BEFORE = (0.0, math.radians(80.0))


def fail(message):
    print("DRAG_FAIL", message, flush=True)
    os._exit(1)


def view3d():
    window = bpy.context.window_manager.windows[0]
    area = max((a for a in window.screen.areas if a.type == "VIEW_3D"), key=lambda a: a.width * a.height)
    return window, area, next(r for r in area.regions if r.type == "WINDOW")


def rti_file():
    size = 8
    coefficients, rgb = array("f"), array("f")
    for _ in range(size * size):
        coefficients.extend([-0.5, -0.5, 0.0, 0.2, 0.0, 0.99])
        rgb.extend((0.6, 0.5, 0.4))
    path = os.path.join(folder, "tablet.ptm")
    _strata.rti_write(path, {"width": size, "height": size, "basis": "PTM", "color": "LRGB", "terms": 6,
                             "format": "", "coefficients": coefficients, "rgb": rgb})
    return path


def angles():
    settings = bpy.data.objects["Plane"].strata_rti
    return settings.azimuth, settings.elevation


def step():
    try:
        return _step()
    except Exception as error:  # a timer's exception is only printed, and Blender would stay open
        import traceback
        traceback.print_exc()
        fail(f"{type(error).__name__}: {error}")


def _step():
    window, area, region = view3d()
    if state["step"] == 0:
        for obj in list(bpy.data.objects):
            bpy.data.objects.remove(obj)
        with bpy.context.temp_override(window=window, area=area, region=region):
            bpy.ops.mesh.primitive_plane_add(size=2.0)
            plane = bpy.context.active_object
            plane.name = "Plane"
            plane.strata.is_layer = True
            bpy.ops.strata.import_rti(filepath=rti_file(), size=16)
            settings = plane.strata_rti
            settings.light = None
            settings.azimuth, settings.elevation = BEFORE
            bpy.ops.ed.undo_push(message="before Drag Light")
            if bpy.ops.strata.rti_drag_light("INVOKE_DEFAULT") != {"RUNNING_MODAL"}:
                fail("Drag Light did not start")
        state["step"] = 1
        return 1.0
    if state["step"] == 1:
        # half a radius right and up of the disc's centre: azimuth 45 degrees, elevation 45 degrees
        radius = max(40.0, 0.3 * min(region.width, region.height))
        x = region.x + region.width * 0.5 + 0.5 * radius
        y = window.height - (region.y + region.height * 0.5 + 0.5 * radius)  # X counts from the top
        subprocess.run(["xdotool", "mousemove", str(int(x)), str(int(y))], check=True)
        subprocess.run(["xdotool", "mousedown", "1"], check=True)
        subprocess.run(["xdotool", "mouseup", "1"], check=True)
        state["step"] = 2
        return 1.0
    if state["step"] == 2:
        azimuth, elevation = angles()
        if abs(math.degrees(azimuth) - 45.0) > 4.0 or abs(math.degrees(elevation) - 45.0) > 4.0:
            fail(f"after the click the light is at azimuth {math.degrees(azimuth):.1f}, elevation "
                 f"{math.degrees(elevation):.1f} degrees (45, 45 expected)")
        with bpy.context.temp_override(window=window, area=area, region=region):
            bpy.ops.ed.undo()
        azimuth, elevation = angles()
        if abs(azimuth - BEFORE[0]) > 1e-4 or abs(elevation - BEFORE[1]) > 1e-4:
            fail(f"after Ctrl+Z the light is at azimuth {math.degrees(azimuth):.1f}, elevation "
                 f"{math.degrees(elevation):.1f} degrees (0, 80 before)")
        print("DRAG_OK", flush=True)
        os._exit(0)


bpy.context.preferences.view.show_splash = False
bpy.app.timers.register(step, first_interval=1.0)
'''


class DragLightUndoTest(unittest.TestCase):
    def test_a_click_on_the_hemisphere_sets_the_light_and_ctrl_z_gives_the_old_one_back(self):
        if shutil.which("xdotool") is None:
            self.skipTest("xdotool is not installed (scripts/setup.sh)")
        folder = tempfile.mkdtemp(prefix="strata_drag_")
        self.addCleanup(shutil.rmtree, folder, True)
        script = os.path.join(folder, "steps.py")
        with open(script, "w", encoding="utf-8") as handle:
            handle.write(STEPS)
        done = subprocess.run([bpy.app.binary_path, "--factory-startup", "--python", script, "--", folder],
                              capture_output=True, text=True, timeout=300, env=dict(os.environ))
        output = done.stdout + done.stderr
        self.assertEqual(done.returncode, 0, output[-3000:])
        self.assertIn("DRAG_OK", output)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1])

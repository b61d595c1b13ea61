"""File > Export > Strata Transparent Print as a user goes through it in a real window: the folder
browser opens in the last export's folder, the Export button of the browser runs the export (on
its worker thread, with Blender's progress bar), the files land in the chosen folder and the scene
records it as the last export's folder, Preview Print loads that export (not the Export Folder),
Ctrl+Z takes the preview and the record back, and Quick Export then writes into the Export
Folder (not into the folder browsed last).

The browser's button sends an event that only Blender's event loop handles, so the steps run in
a second Blender (same display) from a timer that returns to the loop between them."""

import os
import subprocess
import sys
import tempfile
import unittest

import bpy

STEPS = r'''
import os, sys, bpy, addon_utils
sys.path.insert(0, os.environ["STRATA_BUILD_DIR"])
addon_utils.enable("strata", default_set=True)
folder = sys.argv[sys.argv.index("--") + 1]
last, chosen = os.path.join(folder, "last"), os.path.join(folder, "chosen")
export_folder = os.path.join(folder, "export_folder")
os.makedirs(last), os.makedirs(chosen)
state = {"step": 0, "waited": 0.0}


def fail(message):
    print("BROWSER_FAIL", message, flush=True)
    os._exit(1)


def view3d():
    window = bpy.context.window_manager.windows[0]
    area = max((a for a in window.screen.areas if a.type == "VIEW_3D"), key=lambda a: a.width * a.height)
    return window, area, next(r for r in area.regions if r.type == "WINDOW")


def file_browser():
    for window in bpy.context.window_manager.windows:
        for area in window.screen.areas:
            if area.type == "FILE_BROWSER":
                return window, area, next(r for r in area.regions if r.type == "WINDOW")
    return None


def as_text(path):
    return os.fsdecode(path).rstrip("/")


def step():
    try:
        return _step()
    except Exception as error:  # a timer's exception is only printed, and Blender would stay open
        import traceback
        traceback.print_exc()
        fail(f"{type(error).__name__}: {error}")


def _step():
    window, area, region = view3d()
    scene = bpy.context.scene
    if state["step"] == 0:
        for obj in list(bpy.data.objects):
            bpy.data.objects.remove(obj)
        with bpy.context.temp_override(window=window, area=area, region=region):
            bpy.ops.strata.add_sample_artifact(kind="PLATES")
            meshes = [o for o in scene.objects if o.type == "MESH"]
            for obj in bpy.context.view_layer.objects:
                obj.select_set(obj in meshes)
            bpy.context.view_layer.objects.active = meshes[0]
            if not all(o.strata.is_layer for o in meshes):
                bpy.ops.strata.make_layers()
            scene.strata.export_3mf = False  # the browser's flow is the point here, not the writers
            scene.strata.last_export_dir = last  # as if the last export went there
            scene.strata.export_dir = export_folder
            bpy.ops.ed.undo_push(message="before the export")
            # what File > Export > Strata Transparent Print calls
            bpy.ops.strata.export_print("INVOKE_DEFAULT")
        state["step"] = 1
        return 2.0
    if state["step"] == 1:
        found = file_browser()
        if found is None:
            fail("no file browser opened")
        browser_window, browser_area, browser_region = found
        params = browser_area.spaces.active.params
        if as_text(params.directory) != last:
            fail(f"the browser opened in {as_text(params.directory)!r}, not the last export's {last!r}")
        params.directory = os.fsencode(chosen + "/") if isinstance(params.directory, bytes) else chosen + "/"
        state["step"] = 2
        return 2.0  # the browser lists the new folder (on a job of its own) before its button is pressed
    if state["step"] == 2:
        browser_window, browser_area, browser_region = file_browser()
        with bpy.context.temp_override(window=browser_window, area=browser_area, region=browser_region):
            bpy.ops.file.execute()  # the browser's Export button
        state["step"] = 3
        return 0.5
    if state["step"] == 3:
        done = os.path.isfile(os.path.join(chosen, "report.json")) and scene.strata.last_export_dir == chosen
        if not done:
            state["waited"] += 0.5
            if state["waited"] > 120:
                fail(f"no export in {chosen} after 120 s: {os.listdir(chosen)}, last_export_dir "
                     f"{scene.strata.last_export_dir!r}")
            return 0.5
        if os.listdir(last):
            fail(f"the export also wrote into the browser's first folder: {os.listdir(last)}")
        with bpy.context.temp_override(window=window, area=area, region=region):
            # the panel's Preview Print: the export just made, not the Export Folder (still empty)
            bpy.ops.strata.preview_print()
        preview_name = f"Print Preview ({scene.name})"
        preview = bpy.data.collections.get(preview_name)
        layers = [o for o in scene.objects if o.type == "MESH" and o.strata.is_layer]
        if preview is None or len(preview.objects) != len(layers):
            fail(f"Preview Print loaded {0 if preview is None else len(preview.objects)} objects for "
                 f"{len(layers)} layers")
        with bpy.context.temp_override(window=window, area=area, region=region):
            bpy.ops.ed.undo()  # the preview
            bpy.ops.ed.undo()  # the export's record of its folder
        if bpy.data.collections.get(preview_name) is not None:
            fail("Ctrl+Z left the print preview")
        if bpy.context.scene.strata.last_export_dir != last:
            fail(f"after Ctrl+Z the last export folder is {bpy.context.scene.strata.last_export_dir!r}")
        state["chosen"] = os.stat(os.path.join(chosen, "report.json")).st_mtime_ns
        with bpy.context.temp_override(window=window, area=area, region=region):
            # the panel's Quick Export: the Export Folder, not the folder browsed last
            bpy.ops.strata.export_print("INVOKE_DEFAULT", quick=True)
        state["step"], state["waited"] = 4, 0.0
        return 0.5
    if state["step"] == 4:
        if not os.path.isfile(os.path.join(export_folder, "report.json")):
            state["waited"] += 0.5
            if state["waited"] > 120:
                fail(f"Quick Export wrote nothing into the Export Folder in 120 s; the browsed folder's report "
                     f"changed: {os.stat(os.path.join(chosen, 'report.json')).st_mtime_ns != state['chosen']}")
            return 0.5
        if os.stat(os.path.join(chosen, "report.json")).st_mtime_ns != state["chosen"]:
            fail("Quick Export also wrote into the folder browsed last")
        print("BROWSER_OK", sorted(os.listdir(chosen)), flush=True)
        os._exit(0)


bpy.context.preferences.view.show_splash = False
bpy.app.timers.register(step, first_interval=1.0)
'''


class ExportBrowserTest(unittest.TestCase):
    def test_file_export_browses_from_the_last_folder_exports_there_preview_loads_it_and_undo_takes_it_back(self):
        folder = tempfile.mkdtemp(prefix="strata_browser_")
        script = os.path.join(folder, "steps.py")
        with open(script, "w", encoding="utf-8") as handle:
            handle.write(STEPS)
        done = subprocess.run([bpy.app.binary_path, "--factory-startup", "--python", script, "--", folder],
                              capture_output=True, text=True, timeout=400, env=dict(os.environ))
        output = done.stdout + done.stderr
        self.assertEqual(done.returncode, 0, output[-3000:])
        self.assertIn("BROWSER_OK", output)
        listed = next(line for line in output.splitlines() if line.startswith("BROWSER_OK"))
        self.assertIn("report.json", listed)
        self.assertIn(".stl", listed)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1])

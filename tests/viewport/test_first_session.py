"""The README's first session, clicked through by scripts/first_session.py with real input events
(xdotool) in a fresh Blender window from the default startup scene: every step must pass its
checks on the state and the screen, and leave its screenshot."""

import json
import os
import subprocess
import tempfile
import unittest

import bpy

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SCREENSHOTS = ("session_00_strata_tab.png", "session_01_add_sample.png", "session_02_layer_view.png",
               "session_03_highlight_tint.png", "session_04_preview_print.png", "session_05_validate.png",
               "session_06_render.png")
STEPS = ["start", "add sample", "make layers", "layer view", "pick row 2", "star", "v_alpha", "tint strength",
         "add window", "export", "preview print", "validate", "render", "save and reopen"]


class FirstSessionClickThroughTest(unittest.TestCase):
    def test_the_readme_first_session_clicked_through_in_a_fresh_window(self):
        # its own X display: the clicks must land in that Blender's window, not in this one
        out = tempfile.mkdtemp(prefix="strata_first_session_")
        results = os.path.join(out, "results.json")
        build = os.environ.get("STRATA_BUILD_DIR", os.path.join(ROOT, "build"))
        command = ["xvfb-run", "-a", "-s", "-screen 0 1280x1024x24", bpy.app.binary_path, "--factory-startup",
                   "--python", os.path.join(ROOT, "scripts", "first_session.py"), "--",
                   "--build", build, "--out", out, "--results", results]
        done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=1500)  # 13 min seen at load 7
        log = done.stdout[-4000:] + done.stderr[-2000:]
        self.assertTrue(os.path.isfile(results), "the session wrote no results\n" + log)
        with open(results, encoding="utf-8") as handle:
            outcome = json.load(handle)
        self.assertIsNone(outcome["error"], log)
        self.assertEqual([name for name, _seconds in outcome["steps"]], STEPS, log)
        self.assertEqual(done.returncode, 0, log)
        for name in SCREENSHOTS:
            path = os.path.join(out, name)
            self.assertTrue(os.path.isfile(path), f"no screenshot {name}")
            self.assertGreater(os.path.getsize(path), 20_000, f"{name} is too small to show a drawn window")

"""The zip a user downloads installs and enables: as an extension in Blender 4.2+ (Install
from Disk) and as a legacy add-on in 3.4-4.1. Each runs in a fresh Blender process with its
own empty user folders, so the user's real preferences are never touched."""

import glob
import os
import subprocess
import sys
import tempfile
import unittest

import bpy

import helpers

INSTALL_LEGACY = """
import bpy, addon_utils, sys
bpy.ops.preferences.addon_install(filepath=sys.argv[-1])
module = addon_utils.enable("strata", default_set=True)
assert module is not None, "enable failed"
from strata import _strata
print("STRATA_OK", _strata.__version__, hasattr(bpy.types, "STRATA_PT_main"))
"""

INSTALL_EXTENSION = """
import bpy, sys
bpy.ops.extensions.package_install_files(filepath=sys.argv[-1], repo="user_default", enable_on_install=True)
import importlib
core = importlib.import_module("bl_ext.user_default.strata._strata")
print("STRATA_OK", core.__version__, hasattr(bpy.types, "STRATA_PT_main"))
"""


class PackagingTest(unittest.TestCase):
    def zip_path(self):
        found = glob.glob(os.path.join(helpers.build_dir(), "strata-*.zip"))
        self.assertEqual(len(found), 1, f"one staged zip expected, found {found}")
        return os.path.abspath(found[0])

    def run_fresh(self, script, zip_path):
        home = tempfile.mkdtemp(prefix="strata_install_")
        env = dict(os.environ, BLENDER_USER_CONFIG=os.path.join(home, "config"),
                   BLENDER_USER_SCRIPTS=os.path.join(home, "scripts"),
                   BLENDER_USER_RESOURCES=os.path.join(home, "resources"),
                   BLENDER_USER_EXTENSIONS=os.path.join(home, "extensions"))
        if bpy.app.binary_path and os.path.basename(bpy.app.binary_path).startswith("blender"):
            command = [bpy.app.binary_path, "--background", "--factory-startup", "--python-exit-code", "1",
                       "--python-expr", script, "--", zip_path]
        else:  # the bpy module: a fresh interpreter importing bpy
            command = [sys.executable, "-c", "import bpy\n" + script, zip_path]
        done = subprocess.run(command, env=env, capture_output=True, text=True, timeout=300)
        return done.returncode, done.stdout + done.stderr

    def test_the_zip_installs_and_enables_in_this_blender(self):
        zip_path = self.zip_path()
        extension = bpy.app.version >= (4, 2, 0)
        code, output = self.run_fresh(INSTALL_EXTENSION if extension else INSTALL_LEGACY, zip_path)
        self.assertEqual(code, 0, output[-3000:])
        self.assertIn("STRATA_OK", output, output[-3000:])
        line = next(l for l in output.splitlines() if l.startswith("STRATA_OK"))
        self.assertTrue(line.endswith("True"), f"the Strata panel is registered: {line}")

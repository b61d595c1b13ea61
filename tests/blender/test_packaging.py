"""The zip a user downloads installs and enables as an extension in Blender 4.2+ (Install from
Disk), refuses a platform it does not list, and where the compiled core cannot load still
registers a panel that says why. Each runs in a fresh Blender process with its own empty user
folders, so the user's real preferences are never touched."""

import glob
import os
import shutil
import subprocess
import sys
import tempfile
import unittest
import zipfile

import bpy

import helpers

INSTALL_EXTENSION = """
import bpy, sys
bpy.ops.extensions.package_install_files(filepath=sys.argv[-1], repo="user_default", enable_on_install=True)
import importlib
core = importlib.import_module("bl_ext.user_default.strata._strata")
print("STRATA_OK", core.__version__, hasattr(bpy.types, "STRATA_PT_main"))
"""

# installs a zip whose core cannot load: the add-on must still enable, with the fallback panel
INSTALL_BROKEN = """
import bpy, sys
bpy.ops.extensions.package_install_files(filepath=sys.argv[-1], repo="user_default", enable_on_install=True)
import importlib
fallback = importlib.import_module("bl_ext.user_default.strata.unavailable")
print("STRATA_PANELS", hasattr(bpy.types, "STRATA_PT_main"), hasattr(bpy.types, "STRATA_PT_unavailable"))
print("STRATA_PROBLEM", " | ".join(fallback.problem()))
"""

# installs a zip listing another platform: Blender must refuse it and install nothing
INSTALL_FOREIGN = """
import bpy, os, sys
try:
    bpy.ops.extensions.package_install_files(filepath=sys.argv[-1], repo="user_default", enable_on_install=True)
except RuntimeError as error:
    print("STRATA_REFUSED", str(error).replace(chr(10), " "))
folder = bpy.utils.user_resource("EXTENSIONS", path="user_default")
print("STRATA_INSTALLED", os.path.isdir(os.path.join(folder, "strata")))
"""


EXIT_AT_ONCE = """
import os
sys.stdout.flush()
sys.stderr.flush()
os._exit(0)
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
        else:  # the bpy module: a fresh interpreter importing bpy, ended as runner.py ends it (bpy 4.2's exit)
            command = [sys.executable, "-c", "import bpy\n" + script + EXIT_AT_ONCE, zip_path]
        done = subprocess.run(command, env=env, capture_output=True, text=True, timeout=300)
        return done.returncode, done.stdout + done.stderr

    def setUp(self):
        if bpy.app.version < (4, 2, 0):
            self.skipTest("the zip is an extension, for Blender 4.2+; Blender 3.4 loads the staged folder "
                          "build/strata as a legacy add-on (the runner does so)")

    def altered_zip(self, replace):
        """A copy of the zip with ``replace[name] = bytes`` written over (or added to) its files."""
        folder = tempfile.mkdtemp(prefix="strata_zip_")
        path = os.path.join(folder, os.path.basename(self.zip_path()))
        with zipfile.ZipFile(self.zip_path()) as source, zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as target:
            for item in source.infolist():
                target.writestr(item, replace.pop(item.filename) if item.filename in replace else source.read(item))
            for name, data in replace.items():
                target.writestr(name, data)
        return path

    def test_the_zip_installs_and_enables_in_this_blender(self):
        zip_path = self.zip_path()
        code, output = self.run_fresh(INSTALL_EXTENSION, zip_path)
        self.assertEqual(code, 0, output[-3000:])
        self.assertIn("STRATA_OK", output, output[-3000:])
        line = next(l for l in output.splitlines() if l.startswith("STRATA_OK"))
        self.assertTrue(line.endswith("True"), f"the Strata panel is registered: {line}")

    def test_a_core_missing_a_library_leaves_a_panel_that_says_which_and_what_to_do(self):
        compiler = shutil.which("cc")
        if compiler is None:
            self.skipTest("needs a C compiler (cc) to make a core that needs a missing library")
        folder = tempfile.mkdtemp(prefix="strata_missing_")
        source = os.path.join(folder, "probe.c")
        with open(source, "w", encoding="utf-8") as handle:
            handle.write("int strata_probe(void) { return 1; }\n")
        missing = os.path.join(folder, "libstrata_gone.so")
        subprocess.run([compiler, "-shared", "-fPIC", "-o", missing, source], check=True)
        user = os.path.join(folder, "core.c")  # calls into the library, which then is not shipped
        with open(user, "w", encoding="utf-8") as handle:
            handle.write("int strata_probe(void);\nint strata_core(void) { return strata_probe(); }\n")
        core = os.path.join(folder, "_strata.abi3.so")
        subprocess.run([compiler, "-shared", "-fPIC", "-o", core, user, "-Wl,--no-as-needed", "-L", folder,
                        "-lstrata_gone"], check=True)
        with open(core, "rb") as handle:
            zip_path = self.altered_zip({"_strata.abi3.so": handle.read()})
        code, output = self.run_fresh(INSTALL_BROKEN, zip_path)
        self.assertEqual(code, 0, output[-3000:])
        self.assertIn("STRATA_PANELS False True", output, output[-3000:])
        problem = next(l for l in output.splitlines() if l.startswith("STRATA_PROBLEM"))
        self.assertIn("missing: libstrata_gone.so", problem)
        self.assertIn("Install from Disk", problem)
        self.assertNotIn("Traceback", output)

    def test_the_zip_refuses_a_platform_it_does_not_list(self):
        with zipfile.ZipFile(self.zip_path()) as source:
            manifest = source.read("blender_manifest.toml").decode("utf-8")
        self.assertIn('platforms = ["linux-x64"]', manifest)
        foreign = manifest.replace('platforms = ["linux-x64"]', 'platforms = ["windows-x64"]')
        code, output = self.run_fresh(INSTALL_FOREIGN, self.altered_zip({"blender_manifest.toml": foreign.encode()}))
        self.assertEqual(code, 0, output[-3000:])
        self.assertIn("STRATA_INSTALLED False", output, output[-3000:])
        self.assertRegex(output, r"(?i)platform", output[-3000:])


class FallbackMessageTest(unittest.TestCase):
    """What the fallback panel says for the cases this machine cannot produce."""

    def setUp(self):
        from strata import unavailable

        self.diagnose = unavailable.diagnose

    def test_another_platform_is_named_with_what_to_do(self):
        what, todo = self.diagnose(ImportError("no"), system="win32", machine="AMD64", python=(3, 11))
        self.assertIn("x86-64 Linux only", what)
        self.assertIn("win32", what)
        self.assertIn("x86-64 Linux", todo)
        what, _todo = self.diagnose(ImportError("no"), system="linux", machine="aarch64", python=(3, 11))
        self.assertIn("aarch64", what)

    def test_python_310_of_the_official_34_to_40_builds_asks_for_blender_42(self):
        what, todo = self.diagnose(ImportError("no"), system="linux", machine="x86_64", python=(3, 10))
        self.assertIn("Python 3.10", what)
        self.assertIn("Blender 4.2 or newer", todo)

    def test_a_too_old_glibc_says_which_floor(self):
        error = ImportError("/lib64/libc.so.6: version `GLIBC_2.35' not found (required by _strata.abi3.so)")
        what, todo = self.diagnose(error, system="linux", machine="x86_64", python=(3, 11))
        self.assertIn("GLIBC_2.35", what)
        self.assertIn("glibc 2.28", todo)

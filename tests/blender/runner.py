"""Runs the Blender-side tests (tests/blender/test_*.py) inside Blender.

    blender --background --factory-startup --python-exit-code 1 --python tests/blender/runner.py -- [options]
    .venv/bin/python tests/blender/runner.py [options]          # the bpy module (Blender 4.5)

Options: --build DIR (where the staged add-on strata/ and the zip live, default build), --results
FILE (JSON with passed/failed/skipped counts), -k SUBSTRING (only tests whose id contains it),
--tests DIR (default: this folder), --zip (Blender 4.2+: install the extension zip). The add-on
never comes from the source tree, so packaging is tested on every run: with --zip the zip
build/strata-<version>-linux_x64.zip is installed the way Install from Disk does, into empty user
folders of a temporary home, and enabled as the extension bl_ext.user_default.strata; without
it (Blender 3.4, which has no extensions) the staged folder is enabled as a legacy add-on.
Either way the tests import it as ``strata``. Exits 1 when a test fails or errors.
"""

import argparse
import glob
import importlib
import importlib.abc
import importlib.util
import json
import os
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else sys.argv[1:]
    parser = argparse.ArgumentParser(prog="runner.py")
    parser.add_argument("--build", default=os.path.join(HERE, "..", "..", "build"))
    parser.add_argument("--results", default=None)
    parser.add_argument("-k", dest="pattern", default=None)
    parser.add_argument("--tests", default=HERE)
    parser.add_argument("--zip", action="store_true", help="install the extension zip (Blender 4.2+)")
    return parser.parse_args(argv)


def enable_addon(build_dir):
    import bpy  # noqa: F401  (the bpy module puts Blender's scripts, addon_utils among them, on sys.path)
    import addon_utils

    staged = os.path.abspath(build_dir)
    if not os.path.isfile(os.path.join(staged, "strata", "__init__.py")):
        raise SystemExit(f"runner: no staged add-on in {staged}/strata (build first)")
    sys.path.insert(0, staged)
    module = addon_utils.enable("strata", default_set=True, handle_error=_raise)
    if module is None:
        raise SystemExit("runner: the strata add-on failed to enable")
    return module


def _raise(error):
    raise error


EXTENSION_MODULE = "bl_ext.user_default.strata"


def isolate_user_folders():
    """Points Blender's user folders (preferences, extensions) at an empty temporary home, so that
    installing the zip neither sees nor touches the real user's. Must run before bpy is imported."""
    home = tempfile.mkdtemp(prefix="strata_runner_home_")
    for variable, name in (("BLENDER_USER_CONFIG", "config"), ("BLENDER_USER_SCRIPTS", "scripts"),
                           ("BLENDER_USER_RESOURCES", "resources"), ("BLENDER_USER_EXTENSIONS", "extensions")):
        os.environ[variable] = os.path.join(home, name)
    return home


def install_zip(build_dir):
    """Installs build/strata-*-linux_x64.zip as a user does (Install from Disk: the extensions
    operator, into the user repository, enabled on install) and makes ``strata`` its alias."""
    import bpy

    found = sorted(glob.glob(os.path.join(os.path.abspath(build_dir), "strata-*-linux_x64.zip")))
    if len(found) != 1:
        raise SystemExit(f"runner: one extension zip expected in {build_dir}, found {found} (build first)")
    result = bpy.ops.extensions.package_install_files(filepath=found[0], repo="user_default",
                                                      enable_on_install=True)
    if result != {"FINISHED"} or EXTENSION_MODULE not in sys.modules:
        raise SystemExit(f"runner: installing {found[0]} as an extension failed ({result})")
    for name in [n for n in sys.modules if n == EXTENSION_MODULE or n.startswith(EXTENSION_MODULE + ".")]:
        sys.modules["strata" + name[len(EXTENSION_MODULE):]] = sys.modules[name]  # those loaded already
    sys.meta_path.insert(0, _ExtensionAlias())  # and those imported later
    os.environ["STRATA_ADDON_MODULE"] = EXTENSION_MODULE
    return sys.modules[EXTENSION_MODULE]


class _ExtensionAlias(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """``import strata[.x]`` gives the installed extension's module bl_ext.user_default.strata[.x],
    the same object (never a second copy, whose classes and state would differ)."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname != "strata" and not fullname.startswith("strata."):
            return None
        real = importlib.import_module(EXTENSION_MODULE + fullname[len("strata"):])
        return importlib.util.spec_from_loader(fullname, self, is_package=hasattr(real, "__path__"))

    def create_module(self, spec):
        return importlib.import_module(EXTENSION_MODULE + spec.name[len("strata"):])

    def exec_module(self, module):
        pass  # already executed under its real name


def selected(suite, pattern):
    for test in suite:
        if isinstance(test, unittest.TestSuite):
            yield from selected(test, pattern)
        elif pattern is None or pattern in test.id():
            yield test


def run_suite(tests_dir, pattern, results_path, label):
    """Runs the tests of ``tests_dir``/test_*.py whose id contains ``pattern`` (None: all), prints
    the counts after ``label`` and writes them to ``results_path`` (JSON, when given). True when
    tests ran and none failed. tests/viewport/runner.py runs its suite with this too."""
    import bpy

    loader = unittest.TestLoader()
    suite = unittest.TestSuite(selected(loader.discover(tests_dir, pattern="test_*.py", top_level_dir=tests_dir),
                                        pattern))
    result = unittest.TextTestRunner(verbosity=2, stream=sys.stdout).run(suite)
    failed = len(result.failures) + len(result.errors) + len(result.unexpectedSuccesses)
    skipped = len(result.skipped)
    passed = result.testsRun - failed - skipped
    summary = {"passed": passed, "failed": failed, "skipped": skipped, "blender": bpy.app.version_string}
    print(f"{label}: {passed} passed, {failed} failed, {skipped} skipped (Blender {bpy.app.version_string})")
    if results_path:
        with open(results_path, "w", encoding="utf-8") as handle:
            json.dump(summary, handle)
    return failed == 0 and result.testsRun > 0


def main():
    args = parse_args()
    os.environ.setdefault("STRATA_BUILD_DIR", os.path.abspath(args.build))
    sys.path.insert(0, args.tests)
    if args.zip:
        isolate_user_folders()
        install_zip(args.build)
    else:
        enable_addon(args.build)
    import bpy

    print(f"runner: Blender {bpy.app.version_string}, background={bpy.app.background}")
    all_passed = run_suite(args.tests, args.pattern, args.results, "runner")
    sys.stdout.flush()
    sys.stderr.flush()
    if not bpy.app.binary_path or not os.path.basename(bpy.app.binary_path).startswith("blender"):
        # the bpy module 4.2 crashes while exiting once any class with a property callback was
        # registered (it frees the classes after Python; a bare PropertyGroup with an update=
        # does it too), so the module's process ends here, its results written
        os._exit(0 if all_passed else 1)
    if not all_passed:
        sys.exit(1)


if __name__ == "__main__":
    main()

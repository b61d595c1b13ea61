"""Runs the Blender-side tests (tests/blender/test_*.py) inside Blender.

    blender --background --factory-startup --python-exit-code 1 --python tests/blender/runner.py -- [options]
    .venv/bin/python tests/blender/runner.py [options]          # the bpy module (Blender 4.5)

Options: --build DIR (where the staged add-on strata/ lives, default build), --results FILE
(JSON with passed/failed/skipped counts), -k SUBSTRING (only tests whose id contains it),
--tests DIR (default: this folder). The add-on is enabled from the staged build, never from
the source tree, so packaging is tested on every run. Exits 1 when a test fails or errors.
"""

import argparse
import json
import os
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else sys.argv[1:]
    parser = argparse.ArgumentParser(prog="runner.py")
    parser.add_argument("--build", default=os.path.join(HERE, "..", "..", "build"))
    parser.add_argument("--results", default=None)
    parser.add_argument("-k", dest="pattern", default=None)
    parser.add_argument("--tests", default=HERE)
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
    enable_addon(args.build)
    import bpy

    print(f"runner: Blender {bpy.app.version_string}, background={bpy.app.background}")
    all_passed = run_suite(args.tests, args.pattern, args.results, "runner")
    sys.stdout.flush()
    if not all_passed:
        sys.exit(1)


if __name__ == "__main__":
    main()

"""Runs the real-window tests (tests/viewport/test_*.py) in a Blender with a window.

    xvfb-run -a -s "-screen 0 1280x1024x24" blender --factory-startup --python-exit-code 1 \
        --python tests/viewport/runner.py -- [--build DIR] [--results FILE] [-k SUBSTRING] [--screenshots DIR]

The window must exist and have drawn before a test can look at it, so the tests run from a
timer once Blender's event loop is up; `viewport_helpers.redraw()` forces a synchronous draw.
Blender quits with exit code 1 when a test fails or errors (and 0 otherwise).
"""

import argparse
import importlib.util
import os
import sys
import traceback

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "scripts"))
import blender_window  # noqa: E402


def load_blender_runner():
    """tests/blender/runner.py as a module, for its run_suite() (loaded by path: this file is
    called runner.py too)."""
    spec = importlib.util.spec_from_file_location("blender_runner", os.path.join(HERE, "..", "blender", "runner.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="runner.py")
    parser.add_argument("--build", default=os.path.join(HERE, "..", "..", "build"))
    parser.add_argument("--results", default=None)
    parser.add_argument("-k", dest="pattern", default=None)
    parser.add_argument("--screenshots", default=os.path.join(HERE, "..", "..", "out", "screenshots"))
    return parser.parse_args(argv)


ARGS = parse_args()


def run_tests():
    import bpy

    exit_code = 1
    try:
        os.environ["STRATA_BUILD_DIR"] = os.path.abspath(ARGS.build)
        os.environ["STRATA_SCREENSHOTS"] = os.path.abspath(ARGS.screenshots)
        os.makedirs(ARGS.screenshots, exist_ok=True)
        sys.path.insert(0, HERE)
        sys.path.insert(0, os.path.abspath(ARGS.build))
        import addon_utils

        if addon_utils.enable("strata", default_set=True) is None:
            raise RuntimeError("the strata add-on failed to enable")
        print(f"viewport runner: Blender {bpy.app.version_string}, background={bpy.app.background}")
        all_passed = load_blender_runner().run_suite(HERE, ARGS.pattern, ARGS.results, "viewport runner")
        exit_code = 0 if all_passed else 1
    except Exception:  # the runner itself broke: say why, then fail
        traceback.print_exc()
    blender_window.exit_blender(exit_code)


blender_window.start("viewport runner", run_tests)

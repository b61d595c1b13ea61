"""Shared pieces of the Blender-side benchmarks (run inside Blender with --python)."""

import os
import statistics
import sys
import time


def median_time(function, repeat):
    """Median wall time in seconds of ``repeat`` calls of ``function``."""
    times = []
    for _ in range(repeat):
        started = time.perf_counter()
        function()
        times.append(time.perf_counter() - started)
    return statistics.median(times)


def enable_staged_addon(build_dir):
    """Enables the add-on staged in ``build_dir``/strata (the one the tests use)."""
    import addon_utils

    sys.path.insert(0, os.path.abspath(build_dir))
    if addon_utils.enable("strata", default_set=True) is None:
        raise SystemExit(f"the strata add-on in {build_dir} failed to enable (was it built?)")

"""Issue 18, item 5: an artifact of 12 M triangles end to end in one Blender session, against the
same steps on the 744K scene in the same session (BENCHMARKS.md, "Scale").

    xvfb-run -a -s "-screen 0 1280x1100x24" blender --factory-startup --window-geometry 0 0 1024 1024 \\
        --python bench/bench_scale_blender.py -- [--build build] [--out results.json] [--scales 352,1414]

Each scale is issue 18's scene (bench_common.nested_spheres): three nested UV spheres of 2 x
segments² triangles each, smooth shaded as scans are, the outer one with a 4096² PNG base-colour
image, the second tinted. 352 segments give 743,424 triangles, 1414 give 11,996,376 (three layers
of about 4 M, the size of a large photogrammetry scan). Per scale, one after the other, as a user
would:
  * Make Layers from the selected spheres (the operator orders them by CGAL nesting tests);
  * the layer view on (the toggle, then its first frame: the GPU batches and the texture) and a
    redraw of it, against one frame of Blender's Solid drawing;
  * Render Layer View at 1024², first and second;
  * Add Window, then the print export with that one window (all formats);
  * Validate Layers.
Every operator is run as a click runs it (INVOKE_DEFAULT, in the 3D View; the export as the panel's
Quick Export): for the ones with a progress bar, the time the UI is held before the bar shows (the
main thread's gathering) is reported apart from the time to the worker's end. Each step's wall time
and the process's peak resident memory during it (VmHWM, reset before the step; Mesa llvmpipe's GPU
memory is process memory here) go into the results, with the ratio of each step's time at the
largest scale to its time at the smallest (time linear in the triangle count is the ratio of the
triangle counts).
"""

import argparse
import json
import os
import shutil
import sys
import tempfile
import threading
import time
import traceback

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
import blender_window  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_common import nested_spheres, peak_rss_mb, reset_peak_rss, rss_mb  # noqa: E402


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="bench_scale_blender.py")
    parser.add_argument("--build", default="build")
    parser.add_argument("--out", default=None)
    parser.add_argument("--scales", default="352,1414", help="sphere segments per scale, smallest first")
    parser.add_argument("--size", type=int, default=1024, help="Render Layer View's width and height")
    return parser.parse_args(argv)


ARGS = parse_args()


def in_view3d(operator, *args, **kwargs):
    """``operator('INVOKE_DEFAULT', ...)`` in the largest 3D View, as a click runs it."""
    import bpy

    window, area, region = blender_window.largest_view3d()
    with bpy.context.temp_override(window=window, area=area, region=region):
        return operator("INVOKE_DEFAULT", *args, **kwargs)


def job_running(thread_name):
    return any(t.name == thread_name and t.is_alive() for t in threading.enumerate())


def timed(name, start, thread_name=None):
    """A step: ``start()`` on the main thread, then (for an operator with a progress bar, whose
    worker is the thread ``thread_name``) the wait until its worker has ended and its modal
    operator has finished. Yields the seconds to wait between polls; returns the step's row. The
    worker's end is taken by a watching thread, not by the polls: between two polls the main
    thread may spend a frame's time redrawing (long under llvmpipe), which the worker does not
    wait for."""
    before = rss_mb()
    reset_peak_rss()
    started = time.perf_counter()
    result = start()
    held = time.perf_counter() - started
    wall = held
    if thread_name is not None:
        assert result == {"RUNNING_MODAL"}, (name, result)
        ended = []

        def watch():
            while job_running(thread_name):
                time.sleep(0.002)
            ended.append(time.perf_counter())

        watcher = threading.Thread(target=watch, name="bench-watch")
        watcher.start()
        while watcher.is_alive():
            yield 0.05
        yield 0.3  # the modal operator's next timer event (every 0.1 s) ends it and reports
        wall = ended[0] - started
    else:
        assert result in ({"FINISHED"}, None), (name, result)
    peak = peak_rss_mb()
    row = {"step": name, "seconds": wall, "ui_held_seconds": held, "progress_bar": thread_name is not None,
           "peak_mb": peak, "peak_over_before_mb": peak - before, "kept_mb": rss_mb() - before}
    bar = ", then a progress bar" if thread_name else ""
    print(f"bench_scale: {name:34s} {wall:7.2f} s (UI held {held:6.2f} s{bar})"
          f"  peak {row['peak_mb']:6.0f} MB (+{row['peak_over_before_mb']:5.0f})", flush=True)
    return row


def one_scale(segments, folder):
    """The steps on the scene of ``segments``; yields poll waits, returns the scale's rows."""
    import bpy

    textures = tempfile.mkdtemp(prefix="strata_bench_textures_", dir=folder)
    out = tempfile.mkdtemp(prefix="strata_bench_export_", dir=folder)
    rows = []
    scene_started, empty = time.perf_counter(), rss_mb()
    spheres = nested_spheres(4096, textures, segments=segments, smooth=True, as_layers=False)
    triangles = 2 * segments * segments * len(spheres)
    print(f"bench_scale: {triangles:,} triangles, scene built in {time.perf_counter() - scene_started:.1f} s, "
          f"holds {rss_mb() - empty:.0f} MB", flush=True)
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj in spheres)
    bpy.context.view_layer.objects.active = spheres[0]
    _w, area, _r = blender_window.largest_view3d()
    r3d = area.spaces.active.region_3d
    r3d.view_location, r3d.view_distance = (0.0, 0.0, 0.0), 4.0

    def one_frame():
        blender_window.redraw_ms(1)

    one_frame()  # Blender's own first drawing of the new scene (its batches)
    rows.append((yield from timed("Blender Solid, one frame", one_frame)))
    rows.append((yield from timed("Make Layers", lambda: in_view3d(bpy.ops.strata.make_layers),
                                  "strata-make-layers")))
    bpy.context.scene.strata.view_mode = "LAYERS"

    def toggle_and_first_frame():
        blender_window.set_layer_view(True)
        one_frame()

    rows.append((yield from timed("Layer View on, first frame", toggle_and_first_frame)))
    rows.append((yield from timed("Layer View, one frame", one_frame)))
    for which in ("first", "second"):
        rows.append((yield from timed(
            f"Render Layer View {ARGS.size}², {which}",
            lambda: in_view3d(bpy.ops.strata.render_layer_view, width=ARGS.size, height=ARGS.size), "strata-render")))
    rows.append((yield from timed("Add Window", lambda: in_view3d(bpy.ops.strata.add_window))))
    rows.append((yield from timed(
        "Export Transparent Print, 1 window",
        lambda: in_view3d(bpy.ops.strata.export_print, directory=out, quick=True), "strata-export")))
    written = sorted(os.listdir(out))
    assert any(name.endswith(".3mf") for name in written), written
    rows.append((yield from timed("Validate Layers", lambda: in_view3d(bpy.ops.strata.validate_layers),
                                  "strata-validate")))
    blender_window.set_layer_view(False)
    report = sys.modules["strata.validation"].last_report(bpy.context.scene)
    assert report is not None and report["ok"], "Validate Layers did not find the spheres valid and nested"
    assert "Strata Layer View" in bpy.data.images, "Render Layer View made no image"
    shutil.rmtree(textures, ignore_errors=True)
    shutil.rmtree(out, ignore_errors=True)
    return {"segments": segments, "triangles": triangles, "files_written": written, "steps": rows}


def work():
    results = blender_window.strata_in_full_view(ARGS.build)
    folder = tempfile.mkdtemp(prefix="strata_bench_scale_")
    try:
        scales = []
        for segments in (int(s) for s in ARGS.scales.split(",")):
            scales.append((yield from one_scale(segments, folder)))
        results["scales"] = scales
        small, large = scales[0], scales[-1]
        results["triangle_ratio"] = large["triangles"] / small["triangles"]
        results["time_ratio"] = {
            a["step"]: b["seconds"] / a["seconds"] for a, b in zip(small["steps"], large["steps"]) if a["seconds"] > 0}
        results["peak_mb"] = max(row["peak_mb"] for scale in scales for row in scale["steps"])
        for step, ratio in results["time_ratio"].items():
            print(f"bench_scale: {step:34s} x{ratio:6.1f} for x{results['triangle_ratio']:.1f} triangles")
        print(f"bench_scale: peak resident memory of the session {results['peak_mb']:.0f} MB")
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    if ARGS.out:
        with open(ARGS.out, "w", encoding="utf-8") as handle:
            json.dump(results, handle, indent=1)


STEPS = None


def step():
    """The timer: runs work() one poll at a time, so modal operators get their events between."""
    global STEPS
    try:
        if STEPS is None:
            STEPS = work()
        return next(STEPS)
    except StopIteration:
        blender_window.exit_blender(0)
    except Exception:
        traceback.print_exc()
        blender_window.exit_blender(1)
    return None


blender_window.start("bench_scale_blender.py", step)

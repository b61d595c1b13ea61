"""Render Layer View end to end against its native render, in one Blender process (BENCHMARKS.md,
"Render Layer View").

    blender --background --factory-startup --python bench/bench_render_blender.py -- --build build \\
        [--size 1024] [--texture 4096] [--generated-textures] [--repeat 5] [--profile] [--memory]

The scene of issue 18: three nested UV spheres of 247,808 triangles each (743,424 in all), the
outer one with a 4096 x 4096 base-colour texture, PBR, seen by a camera at 1024 x 1024. Measures,
in this order and in the same process:
  * the native render alone (``_strata.render`` on arguments gathered beforehand): the baseline;
  * ``strata.render_layer_view(filepath=...png)`` on a scene never rendered (nothing kept from
    before: the first render after opening a file), then again on the unchanged scene (what
    the gatherer kept is reused); each as the ratio to the native render;
  * with ``--memory``: the peak resident memory of each step over the scene's own (the kernel's
    peak, VmHWM, reset before each step through /proc/self/clear_refs);
  * with ``--profile``: a cProfile of one first and one second operator run.
Prints medians of ``--repeat`` runs.
"""

import argparse
import cProfile
import os
import pstats
import shutil
import statistics
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_common import add_texture_arguments, enable_staged_addon, nested_spheres, peak_over, rss_mb  # noqa: E402


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="bench_render_blender.py")
    parser.add_argument("--build", default="build")
    parser.add_argument("--size", type=int, default=1024)
    add_texture_arguments(parser)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--profile", action="store_true")
    parser.add_argument("--memory", action="store_true")
    return parser.parse_args(argv)


def main():
    args = parse_args()
    import bpy

    enable_staged_addon(args.build)
    from strata import _strata, render

    try:
        from strata.gather import store
    except ImportError:  # a build from before the gatherer kept anything (to compare with it)
        store = None
    forget = store.clear if store is not None else (lambda: None)

    before_scene = rss_mb()
    textures = None if args.generated_textures else tempfile.mkdtemp(prefix="strata_bench_textures_")
    spheres = nested_spheres(args.texture, textures)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    triangles = sum(p.loop_total - 2 for o in spheres for p in o.evaluated_get(depsgraph).data.polygons)
    print(f"bench: three nested UV spheres, {triangles:,} triangles, a {args.texture}^2 texture, "
          f"{args.size}^2, Blender {bpy.app.version_string}, scene RSS {rss_mb() - before_scene:.0f} MB over an "
          f"empty Blender")
    out = tempfile.mkdtemp(prefix="strata_bench_render_")
    png = os.path.join(out, "view.png")
    size = {"width": args.size, "height": args.size}

    def operator():
        result = bpy.ops.strata.render_layer_view(filepath=png, **size)
        assert result == {"FINISHED"}, result

    def first():
        forget()  # as after opening the file: nothing kept
        operator()

    try:
        arguments = render.render_arguments(bpy.context, **size)
        forget()
        times = {"native render": [], "operator, first render": [], "operator, again": []}
        for _ in range(args.repeat):  # interleaved, so load changes hit all three alike
            for name, work in (("native render", lambda: _strata.render(**arguments)),
                               ("operator, first render", first), ("operator, again", operator)):
                started = time.perf_counter()
                work()
                times[name].append(time.perf_counter() - started)
        native = statistics.median(times["native render"])
        for name, values in times.items():
            median = statistics.median(values)
            print(f"time: {name:24s} median {median * 1000:7.0f} ms  ({median / native:.2f}x native; "
                  f"{', '.join(f'{v * 1000:.0f}' for v in values)} ms)")
        if args.memory:
            del arguments
            forget()
            for name, work in (("operator, first render", first), ("operator, again", operator)):
                base = rss_mb()
                _, peak = peak_over(work)
                print(f"memory: {name:24s} peak {peak:6.0f} MB over the scene (kept after: {rss_mb() - base:+.0f} MB)")
        if args.profile:
            for name, work in (("first render", first), ("again", operator)):
                profile = cProfile.Profile()
                profile.runcall(work)
                print(f"profile: {name}")
                pstats.Stats(profile).sort_stats("cumulative").print_stats(14)
    finally:
        shutil.rmtree(out, ignore_errors=True)
        if textures:
            shutil.rmtree(textures, ignore_errors=True)


main()

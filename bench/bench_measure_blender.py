"""Benchmark: Measure Thickness and Measure Change end to end in Blender on the sample three plates
(744,480 triangles).

    blender --background --factory-startup --python bench/bench_measure_blender.py -- [--build build] [--repeat 3] [--detail 2]

Times bpy.ops.strata.measure_thickness() (gather the evaluated meshes, both pairs measured
natively, stats, attributes stored) and bpy.ops.strata.measure_change() (plate 0 against plate 1)
against their native calls alone on the same buffers, in the same session. Prints medians of the
wall time and of the process's CPU time (all threads: on the shared machine it depends less on
the load than the wall time does) and the ratios.
"""

import argparse
import os
import resource
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_common import enable_staged_addon  # noqa: E402


def median_times(function, repeat):
    """(median wall, median CPU seconds of all threads) of ``repeat`` calls of ``function``."""
    walls, cpus = [], []
    for _ in range(repeat):
        usage = resource.getrusage(resource.RUSAGE_SELF)
        started, started_cpu = time.perf_counter(), usage.ru_utime + usage.ru_stime
        function()
        usage = resource.getrusage(resource.RUSAGE_SELF)
        walls.append(time.perf_counter() - started)
        cpus.append(usage.ru_utime + usage.ru_stime - started_cpu)
    return statistics.median(walls), statistics.median(cpus)


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="bench_measure_blender.py")
    parser.add_argument("--build", default="build")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--detail", type=int, default=2)
    return parser.parse_args(argv)


def main():
    args = parse_args()
    enable_staged_addon(args.build)
    import bpy
    from strata import _strata, bridge

    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    bpy.ops.strata.add_sample_artifact(kind="PLATES", detail=args.detail)
    scene = bpy.context.scene
    plates = bridge.layer_objects(scene)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    meshes = [bridge.mesh_arrays(o, depsgraph, uvs=False, normals=False) for o in plates]
    triangles = sum(len(m["tri_vertices"]) // 3 for m in meshes)
    # the operator's own native call: both pairs at once
    native_thickness = median_times(
        lambda: _strata.measure_thickness_pairs([{"mesh": meshes[i], "inner": meshes[i + 1]} for i in range(2)]),
        args.repeat)
    operator_thickness = median_times(lambda: bpy.ops.strata.measure_thickness(), args.repeat)
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj in plates[:2])
    bpy.context.view_layer.objects.active = plates[0]
    native_change = median_times(lambda: _strata.measure_change(meshes[0], meshes[1]), args.repeat)
    operator_change = median_times(lambda: bpy.ops.strata.measure_change(), args.repeat)
    print(f"\nBlender {bpy.app.version_string}, {triangles:,} triangles in {len(plates)} plates, median of {args.repeat}, "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cpus (wall ms, CPU ms of all threads)")
    for label, (wall, cpu), (base_wall, base_cpu) in [
        ("native measure_thickness, both pairs", native_thickness, native_thickness),
        ("bpy.ops.strata.measure_thickness()", operator_thickness, native_thickness),
        ("native measure_change, one pair", native_change, native_change),
        ("bpy.ops.strata.measure_change()", operator_change, native_change),
    ]:
        print(f"{label:40s} {wall * 1000:8.0f} ms {cpu * 1000:8.0f} ms CPU  {wall / base_wall:.2f}x wall  "
              f"{cpu / base_cpu:.2f}x CPU")


main()

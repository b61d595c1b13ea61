"""Benchmark: Validate Layers end to end in Blender on the sample three plates (744,480 triangles).

    blender --background --factory-startup --python bench/bench_validate_blender.py -- [--build build] [--repeat 3] [--detail 2]

Times bpy.ops.strata.validate_layers() (gathering the evaluated meshes through the bridge + the
native CGAL validation, report stored on the scene) against its own native part alone on the same
buffers and its gathering alone, measured in the same session, calls interleaved (native,
gathering, operator, native, ...). Prints the median and the least wall time of each, the median
CPU time of all threads (on a machine shared with other work the wall time depends on the load,
the CPU time hardly), and the ratio to the native call. The native call uses the thread count the
operator uses (scene.render.threads).
"""

import argparse
import os
import resource
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_common import enable_staged_addon  # noqa: E402


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="bench_validate_blender.py")
    parser.add_argument("--build", default="build")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--detail", type=int, default=2)
    return parser.parse_args(argv)


def main():
    args = parse_args()
    enable_staged_addon(args.build)
    import bpy
    from strata import _strata, validation

    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    bpy.ops.strata.add_sample_artifact(kind="PLATES", detail=args.detail)
    scene = bpy.context.scene
    depsgraph = bpy.context.evaluated_depsgraph_get()
    _, _, meshes = validation.gather(scene, depsgraph)
    triangles = sum(len(m["tri_vertices"]) // 3 for m in meshes)
    threads = scene.render.threads
    calls = {"native": lambda: _strata.validate_layers(meshes, threads=threads),
             "gathering": lambda: validation.gather(scene, bpy.context.evaluated_depsgraph_get()),
             "operator": lambda: bpy.ops.strata.validate_layers()}
    wall, cpu = {k: [] for k in calls}, {k: [] for k in calls}
    for _ in range(args.repeat):
        for key, call in calls.items():
            usage = resource.getrusage(resource.RUSAGE_SELF)
            started, started_cpu = time.perf_counter(), usage.ru_utime + usage.ru_stime
            call()
            usage = resource.getrusage(resource.RUSAGE_SELF)
            wall[key].append(time.perf_counter() - started)
            cpu[key].append(usage.ru_utime + usage.ru_stime - started_cpu)
    report = validation.last_report(scene)
    native = statistics.median(wall["native"])
    print(f"Blender {bpy.app.version_string}, {len(meshes)} layers, {triangles:,} triangles, {threads} threads, "
          f"median of {args.repeat}; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cpus")
    print("| what | wall median | wall min | CPU median | wall vs native |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for key, what in (("native", "native validate_layers"), ("gathering", "gathering alone (validation.gather)"),
                      ("operator", "operator (gather + validate + store)")):
        median = statistics.median(wall[key])
        print(f"| {what} | {median * 1000:,.0f} ms | {min(wall[key]) * 1000:,.0f} ms | "
              f"{statistics.median(cpu[key]) * 1000:,.0f} ms | {median / native:.2f}x |")
    print(f"result: {'all layers valid and nested' if report['ok'] else 'findings'}")

main()

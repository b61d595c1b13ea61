"""Benchmark: Validate Layers end to end in Blender on the sample three plates (744,480 triangles).

    blender --background --factory-startup --python bench/bench_validate_blender.py -- [--build build] [--repeat 3] [--detail 2]

Times bpy.ops.strata.validate_layers() (gathering the evaluated meshes through the bridge + the
native CGAL validation, report stored on the scene) against its own native part alone on the same
buffers, measured in the same session. Prints medians and the ratio.
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_common import enable_staged_addon, median_time  # noqa: E402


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
    native = median_time(lambda: _strata.validate_layers(meshes), args.repeat)
    operator = median_time(lambda: bpy.ops.strata.validate_layers(), args.repeat)
    report = validation.last_report(scene)
    print(f"Blender {bpy.app.version_string}, {len(meshes)} layers, {triangles:,} triangles, median of {args.repeat}")
    print(f"| native validate_layers | {native * 1000:,.0f} ms | 1.00x |")
    print(f"| operator (gather + validate + store) | {operator * 1000:,.0f} ms | {operator / native:.2f}x |")
    print(f"result: {'all layers valid and nested' if report['ok'] else 'findings'}")


main()

"""The section exports against cutting by hand in the same Blender session (BENCHMARKS.md, "Section").

    blender --background --factory-startup --python bench/bench_section_blender.py -- --build build [--repeat 3]

The paper's three plates at 744,480 triangles (3 layers of 248,160), cut by a vertical section
plane through their centre. Measures (median of --repeat runs):
  * strata.export_section: the whole operator (gathering Blender's data, the loops, SVG + JSON),
    and the native call on its own;
  * strata.export_section_print: the whole operator (gathering, loops, kept surfaces, CGAL caps,
    3 STL + 3MF + JSON), and the native call on its own;
  * by hand: what a user gets in Blender without Strata, bmesh's bisect_plane on each layer
    (reading the mesh into bmesh, cutting, keeping one side): the cut surfaces, without caps,
    bands, areas or files.
Prints each and its ratio to the baseline.
"""

import argparse
import json
import math
import os
import shutil
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_common import enable_staged_addon, median_time, plates_as_layers  # noqa: E402


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="bench_section_blender.py")
    parser.add_argument("--build", default="build")
    parser.add_argument("--repeat", type=int, default=3)
    return parser.parse_args(argv)


def main():
    args = parse_args()
    import bmesh
    import bpy
    from mathutils import Vector

    enable_staged_addon(args.build)
    from strata import _strata, section

    layers = plates_as_layers()
    for obj in layers:
        obj.data.calc_loop_triangles()
    triangles = sum(len(o.data.loop_triangles) for o in layers)
    bpy.ops.strata.add_section()
    plane = bpy.context.active_object
    plane.rotation_euler = (math.pi / 2, 0.0, 0.0)  # vertical: the plates' cross-section
    bpy.context.view_layer.update()
    print(f"bench_section: {len(layers)} layers, {triangles} triangles, plane '{plane.name}'")

    out = tempfile.mkdtemp(prefix="strata_bench_section_")
    try:
        svg = os.path.join(out, "section.svg")
        drawing = median_time(lambda: bpy.ops.strata.export_section(filepath=svg), args.repeat)
        arguments = section.section_arguments(bpy.context, svg)
        drawing_native = median_time(lambda: _strata.export_section(**arguments), args.repeat)
        result = _strata.export_section(**arguments)
        loops = sum(l["loop_count"] for l in result["layers"])

        folder = os.path.join(out, "print")
        printing = median_time(lambda: bpy.ops.strata.export_section_print(directory=folder), args.repeat)
        print_args = section.print_arguments(bpy.context, folder)
        printing_native = median_time(lambda: _strata.export_section_print(**print_args), args.repeat)
        cpu = time.process_time()
        report = _strata.export_section_print(**print_args)
        print_cpu = time.process_time() - cpu
        cpu = time.process_time()
        _strata.export_section(**arguments)
        drawing_cpu = time.process_time() - cpu
        band_triangles = sum(b["triangles"] for b in report["bands"])
        with open(os.path.join(folder, "section_print.json"), encoding="utf-8") as f:
            stages = json.load(f)["timings_s"]

        origin = plane.matrix_world.translation.copy()
        normal = (plane.matrix_world.to_3x3() @ Vector((0, 0, 1))).normalized()

        def by_hand():
            for obj in layers:
                bm = bmesh.new()
                bm.from_mesh(obj.data)
                bm.transform(obj.matrix_world)
                geom = bm.verts[:] + bm.edges[:] + bm.faces[:]
                bmesh.ops.bisect_plane(bm, geom=geom, plane_co=origin, plane_no=normal, clear_outer=True)
                bm.free()

        started = time.perf_counter()
        by_hand()
        baseline = time.perf_counter() - started
        if args.repeat > 1:
            baseline = min(baseline, median_time(by_hand, args.repeat - 1))
    finally:
        shutil.rmtree(out, ignore_errors=True)

    print(f"bench_section: loops {loops}, band triangles {band_triangles}, watertight {report['watertight']}, "
          f"native print's own clock {report['seconds']:.3f} s, load average {os.getloadavg()[0]:.1f}")
    print("bench_section: stages of the last native print (wall): " +
          ", ".join(f"{name} {seconds:.3f} s" for name, seconds in stages.items()))
    print(f"bench_section: CPU time (all threads) of one native call: export_section {drawing_cpu:.3f} s, "
          f"export_section_print {print_cpu:.3f} s")
    rows = (
        ("strata.export_section (operator: gather + loops + SVG + JSON)", drawing),
        ("  _strata.export_section (native only)", drawing_native),
        ("strata.export_section_print (operator: gather + bands + 3 STL + 3MF + JSON)", printing),
        ("  _strata.export_section_print (native only)", printing_native),
        ("by hand: bmesh bisect_plane per layer (cut surfaces only)", baseline),
    )
    for name, seconds in rows:
        print(f"bench_section: {name:78s} {seconds:7.3f} s  {seconds / baseline:5.2f}x baseline")


main()

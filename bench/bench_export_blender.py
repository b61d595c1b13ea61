"""Print export against doing it by hand in the same Blender session (BENCHMARKS.md, "Print export").

    blender --background --factory-startup --python bench/bench_export_blender.py -- --build build [--layers 3] \\
        [--texture 4096] [--generated-textures]

The paper's three plates at 744,480 triangles (3 layers), two windows, a 4096 x 4096 base-colour
image per layer (PNG files, as a scan's textures are; made in Blender with --generated-textures). Measures:
  * strata.export_print: the whole one-click export (gathering Blender's data, clip, texture
    rewrite, STL + PNG + OBJ/MTL + 3MF + report.json), the native part on its own too;
  * by hand: what a user would do to get the same cut, a Boolean modifier (Exact solver) per
    layer and window, once as Intersect (the inside piece) and once as Difference (the outside),
    evaluated by the depsgraph; it produces no texture at all.
Prints both and their ratio.
"""

import argparse
import os
import shutil
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_common import add_texture_arguments, enable_staged_addon, textured_plates  # noqa: E402


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="bench_export_blender.py")
    parser.add_argument("--build", default="build")
    parser.add_argument("--layers", type=int, default=3, help="layers cut by hand (1..3; 3 = all)")
    add_texture_arguments(parser)
    return parser.parse_args(argv)


def main():
    args = parse_args()
    import bpy

    enable_staged_addon(args.build)
    from strata import _strata, bridge, export

    scene = bpy.context.scene
    textures = None if args.generated_textures else tempfile.mkdtemp(prefix="strata_bench_textures_")
    layers, windows = textured_plates(args.texture, textures)
    triangles = sum(len(bridge.mesh_arrays(o, bpy.context.evaluated_depsgraph_get(), normals=False)["tri_vertices"])
                    // 3 for o in layers)
    print(f"bench: three plates, {triangles:,} triangles, {len(layers)} layers, {len(windows)} windows, "
          f"{args.texture}^2 textures, Blender {bpy.app.version_string}")

    out = tempfile.mkdtemp(prefix="strata_bench_export_")
    try:
        t0 = time.perf_counter()
        arguments = export.export_arguments(bpy.context, out)
        gathered = time.perf_counter()
        report = _strata.export_print(**arguments)
        native = time.perf_counter()
        print(f"strata: gather {gathered - t0:.2f} s + native export {native - gathered:.2f} s = "
              f"{native - t0:.2f} s ({len(report['files'])} files, watertight {report['watertight']})")
        strata_seconds = native - t0
        for stage, seconds in report["timings"].items():
            print(f"strata:   {stage:32s} {seconds:.2f} s")
        # the operator, end to end, as a user clicks it
        shutil.rmtree(out)
        os.makedirs(out)
        t0 = time.perf_counter()
        bpy.ops.strata.export_print(directory=out)
        operator_seconds = time.perf_counter() - t0
        print(f"strata: operator end to end {operator_seconds:.2f} s")
    finally:
        shutil.rmtree(out, ignore_errors=True)
        if textures:
            shutil.rmtree(textures, ignore_errors=True)

    # by hand: Boolean (Exact) intersect + difference of each layer with each window's box
    bpy.ops.mesh.primitive_cube_add(size=2.0)
    cutter_mesh = bpy.context.active_object.data
    bpy.data.objects.remove(bpy.context.active_object)
    total = 0.0
    cut = 0
    for obj in layers[: max(1, min(3, args.layers))]:
        for window in windows:
            cutter = bpy.data.objects.new("Cutter", cutter_mesh)
            cutter.matrix_world = bridge.window_matrix(window)
            scene.collection.objects.link(cutter)
            for operation in ("INTERSECT", "DIFFERENCE"):
                piece = obj.copy()
                piece.data = obj.data.copy()
                scene.collection.objects.link(piece)
                modifier = piece.modifiers.new("Cut", "BOOLEAN")
                modifier.operation = operation
                modifier.solver = "EXACT"
                modifier.object = cutter
                t0 = time.perf_counter()
                depsgraph = bpy.context.evaluated_depsgraph_get()
                depsgraph.update()
                evaluated = piece.evaluated_get(depsgraph)
                faces = len(evaluated.data.polygons)
                seconds = time.perf_counter() - t0
                total += seconds
                cut += 1
                print(f"boolean: {obj.name} x {window.name} {operation.lower()}: {seconds:.2f} s ({faces:,} faces)")
                bpy.data.objects.remove(piece)
            bpy.data.objects.remove(cutter)
    full = total * (3 * len(windows) * 2) / cut
    print(f"boolean: {cut} cuts took {total:.2f} s; all {3 * len(windows) * 2} cuts of the artifact: {full:.2f} s"
          f"{'' if cut == 3 * len(windows) * 2 else ' (extrapolated)'}")
    clip_texture = max(v for k, v in report["timings"].items() if k.startswith("clip + texture"))
    print(f"ratio: Boolean by hand / Strata clip + texture (slowest layer, layers run in parallel) = "
          f"{full / clip_texture:.1f}x")
    print(f"ratio: Boolean by hand / Strata export = {full / strata_seconds:.1f}x "
          f"(operator end to end: {full / operator_seconds:.1f}x); the Boolean makes no texture")


main()

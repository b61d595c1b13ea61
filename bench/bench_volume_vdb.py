"""Benchmark: a 256^3 OpenVDB file -> 3 layers through strata.import_volume in Blender (the file's
structure check, Blender's volume import, one applied Volume to Mesh per threshold).

    blender --background --factory-startup --python bench/bench_volume_vdb.py -- [--build build] [--size 256] [--repeat 3]
            [--max-triangles 0]
    .venv/bin/python bench/bench_volume_vdb.py [same options]                       # the bpy 4.5 module

The phantom is bench_volume.cpp's (an ellipsoid with surface relief, a shell, a core with an
off-centre inclusion; 0.1 mm voxels), written as a float grid "density" by OpenVDB's own Python
module (through the tests' write_vdb); thresholds 0.5 / 1.5 / 2.5. Baseline in the same session:
Blender's own volume import of the file with the grid loaded; the structure check is timed too.
Prints medians, triangle counts and ratios.
"""

import argparse
import os
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from bench_common import enable_staged_addon, median_time  # noqa: E402


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else sys.argv[1:]
    parser = argparse.ArgumentParser(prog="bench_volume_vdb.py")
    parser.add_argument("--build", default="build")
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--max-triangles", type=int, default=0, help="the operator's Triangle Budget (0: all)")
    return parser.parse_args(argv)


def phantom(n):
    import numpy

    c, s = (n - 1) / 2.0, n / 256.0
    x, y, z = ((axis - c) / s for axis in numpy.mgrid[0:n, 0:n, 0:n].astype(numpy.float64))
    body = numpy.sqrt(x * x / 1.2 + y * y + z * z / 0.8) - 6.0 * numpy.sin(x * 0.08) * numpy.cos(y * 0.07)
    r = numpy.sqrt(x * x + y * y + z * z)
    inclusion = numpy.sqrt((x - 30) ** 2 + (y + 20) ** 2 + z * z)
    values = numpy.zeros((n, n, n), numpy.float32)
    values[body < 110] = 1.0
    values[r < 80] = 2.0
    values[(r < 45) | (inclusion < 12)] = 3.0
    return values


def main():
    args = parse_args()
    import bpy  # first: the bpy module puts Blender's scripts (addon_utils) on sys.path

    enable_staged_addon(args.build)
    from strata.pure import vdb_file

    sys.path.insert(0, os.path.join(HERE, "..", "tests", "blender"))
    from test_volume import write_vdb  # the tests' writer: OpenVDB's own Python module

    path = os.path.join(tempfile.mkdtemp(prefix="strata_bench_vdb_"), "phantom.vdb")
    write_vdb(path, phantom(args.size), 0.1)

    def clear():
        for kind in (bpy.data.objects, bpy.data.meshes, bpy.data.volumes, bpy.data.materials):
            for item in list(kind):
                kind.remove(item)
        for child in list(bpy.context.scene.collection.children):
            bpy.data.collections.remove(child)

    def run():
        clear()
        bpy.ops.strata.import_volume(filepath=path, thresholds="0.5, 1.5, 2.5", unit="MM",
                                     max_triangles=args.max_triangles)

    def read():  # the baseline: Blender's own import of the file with its grid loaded
        clear()
        bpy.ops.object.volume_import(filepath=path, align="WORLD", location=(0.0, 0.0, 0.0))
        grids = bpy.context.active_object.data.grids
        grids.load()
        grids["density"].load()

    check = median_time(lambda: vdb_file.read_grids(path), args.repeat)
    baseline = median_time(read, args.repeat)
    total = median_time(run, args.repeat)
    layers = sorted((o for o in bpy.data.objects if o.type == "MESH"), key=lambda o: o.strata.layer_index)
    print(f"Blender {bpy.app.version_string}: {args.size}^3 .vdb ({os.path.getsize(path) / 1e6:.1f} MB), "
          f"median of {args.repeat}, triangle budget {args.max_triangles or 'none'}")
    print("| layer | threshold | faces | triangles |")
    print("|---|---|---|---|")
    for obj in layers:
        faces = len(obj.data.polygons)
        triangles = sum(len(p.vertices) - 2 for p in obj.data.polygons)
        print(f"| {obj.strata.layer_index} | {obj['strata_threshold']:g} | {faces:,} | {triangles:,} |")
    print(f"structure check: {check * 1000:.2f} ms; Blender's import + grid load (baseline): {baseline * 1000:.0f} ms; "
          f"import -> {len(layers)} layers: {total * 1000:.0f} ms ({total / baseline:.1f}x the baseline)")
    clear()


main()

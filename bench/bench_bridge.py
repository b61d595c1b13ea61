"""Benchmark: gathering a 1,000,000-triangle layer mesh into native buffers (the bridge).

    blender --background --factory-startup --python bench/bench_bridge.py -- [--build build] [--repeat 5]

Measures bridge.mesh_arrays() (evaluated mesh, world space, loop triangles, foreach_get into
array.array) with the options the renderer and the export use, against two baselines in the
same session: Blender's own unavoidable part (to_mesh + calc_loop_triangles, no copying out)
and a naive per-vertex Python loop over the same data. Prints medians and ratios.
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_common import enable_staged_addon, median_time  # noqa: E402


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="bench_bridge.py")
    parser.add_argument("--build", default="build")
    parser.add_argument("--repeat", type=int, default=5)
    return parser.parse_args(argv)


def main():
    args = parse_args()
    enable_staged_addon(args.build)
    import bpy
    from strata import bridge

    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    # a UV-mapped grid of 708 x 708 vertices: 707 * 707 * 2 = 999,698 triangles, with a modifier-free
    # transform so world space costs a matrix multiply
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=707, y_subdivisions=707, size=2.0, calc_uvs=True)
    obj = bpy.context.active_object
    obj.location = (1.0, 2.0, 3.0)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    data = bridge.mesh_arrays(obj, depsgraph)
    triangles = len(data["tri_vertices"]) // 3
    print(f"bench_bridge: Blender {bpy.app.version_string}, {triangles:,} triangles, "
          f"{len(data['positions']) // 3:,} vertices, {len(data['loop_uvs']) // 2:,} corners")

    def blender_only():
        obj_eval = obj.evaluated_get(depsgraph)
        mesh = obj_eval.to_mesh()
        mesh.calc_loop_triangles()
        obj_eval.to_mesh_clear()

    def python_loop():
        obj_eval = obj.evaluated_get(depsgraph)
        mesh = obj_eval.to_mesh()
        matrix = obj_eval.matrix_world
        positions = [c for v in mesh.vertices for c in (matrix @ v.co)]
        obj_eval.to_mesh_clear()
        return positions

    rows = [
        ("Blender to_mesh + loop triangles (floor)", median_time(blender_only, args.repeat)),
        ("bridge: positions + triangles + UVs + normals", median_time(
            lambda: bridge.mesh_arrays(obj, depsgraph), args.repeat)),
        ("bridge: ... + tangents", median_time(
            lambda: bridge.mesh_arrays(obj, depsgraph, tangents=True), args.repeat)),
        ("bridge: positions + triangles only", median_time(
            lambda: bridge.mesh_arrays(obj, depsgraph, uvs=False, normals=False), args.repeat)),
        ("naive Python loop, positions only", median_time(python_loop, max(1, args.repeat // 2))),
    ]
    floor = rows[0][1]
    for name, seconds in rows:
        print(f"  {name:48s} {seconds * 1000:8.1f} ms   {seconds / floor:5.2f}x floor")


main()

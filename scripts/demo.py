"""Strata's main job on the generated sample artifact (the README's `make demo`).

    blender --background --factory-startup --python scripts/demo.py -- --build build --out out/demo

Builds the painted three-layer vessel, makes its layers (outermost first), adds a camera and
a print window, saves OUT/artifact.blend, prints the layer table with the native mesh check's
figures, renders the paper's figure configurations with the native renderer into OUT/ and
exports the transparent print into OUT/print/.
"""

import argparse
import os
import sys
import time


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="demo.py")
    parser.add_argument("--build", default="build")
    parser.add_argument("--out", default=os.path.join("out", "demo"))
    return parser.parse_args(argv)


def enable_addon(build_dir):
    import addon_utils

    sys.path.insert(0, os.path.abspath(build_dir))
    if addon_utils.enable("strata", default_set=True) is None:
        raise SystemExit("demo: the strata add-on failed to enable (was it built?)")


def clear_scene(bpy):
    for collection in (bpy.data.objects, bpy.data.meshes, bpy.data.materials, bpy.data.cameras, bpy.data.lights):
        for item in list(collection):
            collection.remove(item)


def add_camera(bpy, scene):
    from mathutils import Vector

    data = bpy.data.cameras.new("Demo Camera")
    data.lens = 50
    camera = bpy.data.objects.new("Demo Camera", data)
    scene.collection.objects.link(camera)
    # three-quarter view of the vessel (0.67 m tall), from the front-left, slightly above,
    # aimed at its middle so it fills the frame
    camera.location = Vector((-0.62, -0.88, 0.62))
    target = Vector((0.0, 0.0, 0.33))
    camera.rotation_euler = (target - camera.location).to_track_quat("-Z", "Y").to_euler()
    scene.camera = camera
    scene.render.resolution_x = 1024
    scene.render.resolution_y = 1024
    return camera


def layer_table(bpy, scene):
    from strata import _strata, bridge

    depsgraph = bpy.context.evaluated_depsgraph_get()
    rows = []
    for obj in bridge.layer_objects(scene):
        check = _strata.mesh_check(**bridge.mesh_arrays(obj, depsgraph))
        size = [hi - lo for lo, hi in zip(check["bbox_min"], check["bbox_max"])]
        rows.append((obj.strata.layer_index, obj.name, check["vertex_count"], check["triangle_count"],
                     check["degenerate_triangles"], check["non_finite_values"], size))
    print(f"{'layer':>5}  {'name':18s} {'vertices':>9} {'triangles':>10} {'degenerate':>10} {'non-finite':>10}  size (m)")
    for index, name, vertices, triangles, degenerate, non_finite, size in rows:
        dims = " x ".join(f"{s:.3f}" for s in size)
        print(f"{index:5d}  {name:18s} {vertices:9,d} {triangles:10,d} {degenerate:10d} {non_finite:10d}  {dims}")
    return rows


def build_sample_scene(bpy):
    """The painted vessel as layers, a camera and a print window, in an emptied scene."""
    scene = bpy.context.scene
    clear_scene(bpy)
    bpy.ops.strata.add_sample_artifact(kind="VESSEL")
    layer_objects = [o for o in scene.objects if o.type == "MESH"]
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj in layer_objects)
    bpy.context.view_layer.objects.active = layer_objects[0]
    bpy.ops.strata.make_layers()
    add_camera(bpy, scene)
    bpy.ops.strata.add_window()  # opens the front of the vessel
    return scene


def main():
    args = parse_args()
    enable_addon(args.build)
    import bpy
    from strata import render

    os.makedirs(args.out, exist_ok=True)
    started = time.monotonic()

    # 1. the sample artifact, its layers, a camera and a print window
    scene = build_sample_scene(bpy)
    blend_path = os.path.abspath(os.path.join(args.out, "artifact.blend"))
    bpy.ops.wm.save_as_mainfile(filepath=blend_path)
    print(f"\ndemo: saved {blend_path}\n")
    layer_table(bpy, scene)

    # 2. the paper's Figure 1 (a/b/c), 2 (a/b/c) and 3 configurations, rendered natively
    paths = render.render_figures(bpy.context, os.path.abspath(args.out))
    print(f"\ndemo: rendered {', '.join(os.path.basename(p) for p in paths)} into {os.path.abspath(args.out)}")

    # 3. the transparent print export into OUT/print/ (STL, PNG, OBJ+MTL, 3MF, report.json)
    print_dir = os.path.abspath(os.path.join(args.out, "print"))
    bpy.ops.strata.export_print(directory=print_dir)
    print(f"demo: print files in {print_dir}: {', '.join(sorted(os.listdir(print_dir)))}")
    print(f"\ndemo: done in {time.monotonic() - started:.1f} s")


if __name__ == "__main__":
    main()

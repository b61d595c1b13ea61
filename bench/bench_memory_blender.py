"""Peak memory of render, export and validation in Blender (BENCHMARKS.md, "Memory").

    blender --background --factory-startup --python bench/bench_memory_blender.py -- --build build \\
        [--texture 4096] [--generated-textures] [--size 1024]

The paper's three plates at 744,480 triangles (3 layers), a 4096 x 4096 base-colour image per
layer, two windows (the print export's benchmark scene), a camera above them. One after the
other in one process, each step's peak resident memory over the memory before it (the kernel's
VmHWM, reset before each step) and what it keeps afterwards:
  * strata.render_layer_view at 1024 x 1024 (nothing kept from before: a first render);
  * strata.export_print, all formats, into a temporary folder;
  * strata.validate_layers.
"""

import argparse
import os
import shutil
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_common import add_texture_arguments, enable_staged_addon, peak_over, rss_mb, textured_plates  # noqa: E402


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="bench_memory_blender.py")
    parser.add_argument("--build", default="build")
    add_texture_arguments(parser)
    parser.add_argument("--size", type=int, default=1024)
    return parser.parse_args(argv)


def main():
    args = parse_args()
    import bpy
    from mathutils import Vector

    empty = rss_mb()
    enable_staged_addon(args.build)
    from strata import gather

    textures = None if args.generated_textures else tempfile.mkdtemp(prefix="strata_bench_textures_")
    layers, windows = textured_plates(args.texture, textures)
    scene = bpy.context.scene
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    camera.location = (0.0, -0.45, 0.45)
    camera.rotation_euler = (-Vector(camera.location)).to_track_quat("-Z", "Y").to_euler()
    scene.collection.objects.link(camera)
    scene.camera = camera
    scene.strata.shading = "PBR"
    bpy.context.evaluated_depsgraph_get()
    print(f"bench: three plates, 744,480 triangles, {len(layers)} layers, {len(windows)} windows, "
          f"{args.texture}^2 textures, Blender {bpy.app.version_string}; the scene holds "
          f"{rss_mb() - empty:.0f} MB over an empty Blender")
    out = tempfile.mkdtemp(prefix="strata_bench_memory_")
    try:
        gather.store.clear()
        steps = (
            (f"Render Layer View {args.size}^2 (first)",
             lambda: bpy.ops.strata.render_layer_view(width=args.size, height=args.size)),
            ("Export Transparent Print", lambda: bpy.ops.strata.export_print(directory=out)),
            ("Validate Layers", lambda: bpy.ops.strata.validate_layers()),
        )
        for name, work in steps:
            before = rss_mb()
            result, peak = peak_over(work)
            assert result == {"FINISHED"}, (name, result)
            print(f"memory: {name:34s} peak {peak:6.0f} MB over the scene, kept after {rss_mb() - before:+6.0f} MB")
    finally:
        shutil.rmtree(out, ignore_errors=True)
        if textures:
            shutil.rmtree(textures, ignore_errors=True)


main()

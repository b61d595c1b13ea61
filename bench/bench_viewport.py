"""Frame time of the live layer view against alpha blending and Blender's own solid drawing.

    xvfb-run -a -s "-screen 0 1280x1100x24" blender --factory-startup --window-geometry 0 0 1024 1024 \\
        --python bench/bench_viewport.py -- [--build build] [--frames 3] [--out results.json] [--quick]
        [--section] [--interactivity] [--spheres]

With --section only the section's cost is measured: the 744,480-triangle plates at 75 %
coverage, the layer view with an upright section through their centre on vs off (Section View,
docs/section.md), interleaved.

With --interactivity only what a user waits on around the view (issue 18, item 6), on issue 18's
scene (bench_common.nested_spheres: three nested UV spheres, 743,424 triangles, a 4096² PNG
texture): turning the view on for the first time in the session (the operator, then its first
frame, which builds the GPU batches and uploads the texture), then changing v_alpha, a layer's
highlight and a layer's tint: each one redraw, timed, against a redraw with nothing changed, and
what each re-uploaded (the renderer's batch builds and texture uploads).

With --spheres only issue 18, item 1: its scene of three nested spheres (743,424 triangles), the
same at 46,464 and 185,856 triangles, 6 and 9 spheres of 61,952 triangles each, and the first
smooth shaded: per scene
the layer view (PBR) and the alpha blend against Blender's Solid and X-ray drawing of the same
spheres, interleaved, and the bytes the view holds on the GPU (Renderer.gpu_memory).

One Blender session, one 3D View made full-window (no panels) so the region is about
1024 x 1024, the paper's three plates (levels of detail 0/1/2: 46,530 / 186,120 / 744,480
triangles), a fixed view direction zoomed so the artifact covers 50 / 75 / 100 % of the
region. Each frame is a region redraw plus buffer swap (wm.redraw_timer DRAW_SWAP); the
layer view waits for its GPU work inside its draw, so the times include the rasterizer's work
(Mesa llvmpipe rasterizes on the CPU). Measured per configuration, same scene and view:
  (a) Strata layer view   (b) Strata alpha blend   (c) Blender's solid drawing of the objects
and, at level of detail 1 and 75 % coverage, 3 / 6 / 9 layers (copies of the plates, each a
little larger so they overlap on screen). Ratios a/b and a/c are what carries over to real GPUs.
Finally a cProfile of layer-view redraws at levels 0 and 2: the Python work per frame does not
grow with the triangle count.
"""

import argparse
import cProfile
import json
import os
import pstats
import sys
import time
import traceback

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
import blender_window  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_common import nested_spheres  # noqa: E402


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="bench_viewport.py")
    parser.add_argument("--build", default="build")
    parser.add_argument("--frames", type=int, default=3, help="interleaved rounds per configuration")
    parser.add_argument("--out", default=None)
    parser.add_argument("--quick", action="store_true", help="level of detail 0 only (a smoke run)")
    parser.add_argument("--profile-only", action="store_true", help="only the redraw profiles")
    parser.add_argument("--section", action="store_true",
                        help="only the section: the layer view of the 744,480-triangle plates with the section on vs off")
    parser.add_argument("--interactivity", action="store_true",
                        help="only the first toggle and the redraws after changing v_alpha, a highlight or a tint")
    parser.add_argument("--spheres", action="store_true",
                        help="only issue 18's spheres (46K to 743K triangles, 3 to 9 layers) against Blender's Solid and X-ray")
    return parser.parse_args(argv)


ARGS = parse_args()


def coverage():
    """Fraction of the region that the layer view's composite covers (all layers present)."""
    import bpy

    viewport = sys.modules["strata.viewport"]
    window, area, region = blender_window.largest_view3d()
    with bpy.context.temp_override(window=window, area=area, region=region):
        bpy.ops.wm.redraw_timer(type="DRAW", iterations=1)
    flat, width, height = viewport.renderer().read_composite(area.spaces.active.as_pointer())
    alpha = flat[3::4]
    return sum(1 for a in alpha if a > 0.0) / float(width * height)


def distance_for(target):
    """View distance at which the plates cover `target` of the region (bisection)."""
    _w, area, _r = blender_window.largest_view3d()
    r3d = area.spaces.active.region_3d
    lo, hi = 0.05, 20.0
    for _ in range(10):
        mid = (lo * hi) ** 0.5
        r3d.view_distance = mid
        if coverage() >= target:
            lo = mid
        else:
            hi = mid
    r3d.view_distance = lo
    return lo, coverage()


def clear_scene():
    import bpy

    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    for mesh in list(bpy.data.meshes):
        bpy.data.meshes.remove(mesh)


def add_plates(detail, sets=1):
    """The three plates; `sets` > 1 adds scaled copies as layers 3, 4, ... (shared meshes)."""
    import bpy

    assert bpy.ops.strata.add_sample_artifact(kind="PLATES", detail=detail) == {"FINISHED"}
    base = sys.modules["strata.bridge"].layer_objects(bpy.context.scene)
    for s in range(1, sets):
        for obj in base:
            copy = obj.copy()
            bpy.context.scene.collection.objects.link(copy)
            copy.scale = [1.0 + 0.04 * s] * 3
            copy.strata.layer_index = obj.strata.layer_index + 3 * s
    return sys.modules["strata.bridge"].layer_objects(bpy.context.scene)


def _mode(name):
    import bpy

    _w, area, _r = blender_window.largest_view3d()
    area.spaces.active.shading.show_xray = name == "xray"
    if name in ("solid", "xray"):
        blender_window.set_layer_view(False)
    else:
        bpy.context.scene.strata.view_mode = "LAYERS" if name == "layers" else "ALPHA_BLEND"
        blender_window.set_layer_view(True)


def _median(values):
    values = sorted(values)
    return values[len(values) // 2]


def measure_modes(rounds, names=("layers", "blend", "solid")):
    """(a) layer view, (b) alpha blend, (c) Blender's solid drawing (and with "xray" in `names`,
    Blender's X-ray): medians over `rounds` interleaved rounds of one frame each (the machine is
    shared: interleaving spreads the load over them), in ms per frame."""
    import bpy

    viewport = sys.modules["strata.viewport"]
    _w, area, _r = blender_window.largest_view3d()
    times = {name: [] for name in names}
    inner = {"layers": [], "blend": []}
    for name in times:  # warm: batches and targets are built on the first frame
        _mode(name)
        blender_window.redraw_ms(1)
    for _ in range(rounds):
        for name in times:
            _mode(name)
            times[name].append(blender_window.redraw_ms(1))
            if name in inner:
                inner[name].append(viewport.frame_time_ms(area.spaces.active))
    bpy.context.scene.strata.view_mode = "LAYERS"
    _mode("solid")
    a, b, c = (_median(times[n]) for n in ("layers", "blend", "solid"))
    result = {
        "layers_ms": a, "blend_ms": b, "solid_ms": c,
        "layers_draw_ms": _median(inner["layers"]), "blend_draw_ms": _median(inner["blend"]),
        "layers_vs_blend": a / b, "layers_vs_solid": a / c, "times_ms": times,
    }
    if "xray" in times:
        x = _median(times["xray"])
        result.update(xray_ms=x, layers_vs_xray=a / x, blend_vs_xray=b / x)
    return result


# issue 18, item 1: (segments, spheres, smooth) of bench_common.nested_spheres: 46K, 186K and 743K
# triangles in 3 layers, then 6 and 9 layers of 62K triangles each, flat shaded as Blender makes
# them; last the 743K scene smooth shaded, as scans are
SPHERE_SCENES = ((88, 3, False), (176, 3, False), (352, 3, False), (176, 6, False), (176, 9, False), (352, 3, True))


def measure_spheres(rounds):
    """Issue 18, item 1: on issue 18's scene and its smaller and deeper variants, the layer view
    (PBR) and the alpha blend against Blender's Solid and X-ray drawing of the same spheres, and
    what the view holds on the GPU."""
    import shutil
    import tempfile

    viewport = sys.modules["strata.viewport"]
    textures = tempfile.mkdtemp(prefix="strata_bench_textures_")
    _w, area, _r = blender_window.largest_view3d()
    r3d = area.spaces.active.region_3d
    r3d.view_location, r3d.view_distance = (0.0, 0.0, 0.0), 4.0
    rows = []
    try:
        for segments, count, smooth in SPHERE_SCENES:
            nested_spheres(4096, textures, segments, count, smooth)
            row = {"segments": segments, "layers": count, "smooth": smooth, "triangles": 2 * segments * segments * count}
            row.update(measure_modes(rounds, ("layers", "blend", "solid", "xray")))
            _mode("layers")
            blender_window.redraw_ms(1)
            memory = viewport.renderer().gpu_memory()
            _mode("solid")
            row["gpu_memory"] = memory
            row["geometry_bytes_per_triangle"] = memory["geometry"] / row["triangles"]
            rows.append(row)
            print("bench_viewport: spheres", json.dumps({k: v for k, v in row.items() if k != "times_ms"}))
    finally:
        shutil.rmtree(textures, ignore_errors=True)
    return rows


def measure_section(rounds):
    """The layer view with Section View on vs off (an upright section through the plates'
    centre, docs/section.md): medians over `rounds` interleaved rounds of one frame each, in ms."""
    import math

    import bpy

    viewport = sys.modules["strata.viewport"]
    window, area, region = blender_window.largest_view3d()
    with bpy.context.temp_override(window=window, area=area, region=region):
        assert bpy.ops.strata.add_section() == {"FINISHED"}
    bpy.context.view_layer.objects.active.rotation_euler = (math.radians(90.0), 0.0, math.radians(20.0))
    settings = bpy.context.scene.strata
    settings.view_mode = "LAYERS"
    blender_window.set_layer_view(True)
    times = {"off": [], "on": []}
    inner = {"off": [], "on": []}
    for name in times:  # warm
        settings.use_section = name == "on"
        blender_window.redraw_ms(1)
    for _ in range(rounds):
        for name in times:
            settings.use_section = name == "on"
            times[name].append(blender_window.redraw_ms(1))
            inner[name].append(viewport.frame_time_ms(area.spaces.active))
    settings.use_section = False
    blender_window.set_layer_view(False)
    off, on = _median(times["off"]), _median(times["on"])
    return {"off_ms": off, "on_ms": on, "off_draw_ms": _median(inner["off"]), "on_draw_ms": _median(inner["on"]),
            "on_vs_off": on / off, "times_ms": times}


def measure_interactivity(rounds):
    """Issue 18, item 6: the first toggle, then one redraw after each change of v_alpha, a
    highlight and a tint, against a redraw of an unchanged view; medians over `rounds`, in ms,
    with the batch builds and texture uploads each change caused."""
    import tempfile

    import bpy

    viewport = sys.modules["strata.viewport"]
    textures = tempfile.mkdtemp(prefix="strata_bench_textures_")
    spheres = nested_spheres(4096, textures)
    window, area, region = blender_window.largest_view3d()
    r3d = area.spaces.active.region_3d
    r3d.view_location, r3d.view_distance = (0.0, 0.0, 0.0), 4.0
    settings = bpy.context.scene.strata
    settings.view_mode = "LAYERS"
    blender_window.redraw_ms(1)  # Blender's own drawing of the new scene first (its batches, the texture's first load)
    started = time.perf_counter()
    blender_window.set_layer_view(True)
    toggled = time.perf_counter()
    first_frame = blender_window.redraw_ms(1)
    result = {"triangles": 743424, "texture": 4096, "toggle_operator_ms": (toggled - started) * 1000.0,
              "first_frame_ms": first_frame, "first_toggle_ms": (toggled - started) * 1000.0 + first_frame}
    stats = viewport.renderer().stats

    def change(name):
        if name == "v_alpha":
            settings.v_alpha = 0.7 if settings.v_alpha < 0.6 else 0.5
        elif name == "highlight":
            spheres[1].strata.highlight = not spheres[1].strata.highlight
        elif name == "tint":
            spheres[2].strata.tint_strength = 0.6 if spheres[2].strata.tint_strength < 0.3 else 0.0

    names = ("unchanged", "v_alpha", "highlight", "tint")
    times = {n: [] for n in names}
    uploads = {n: 0 for n in names}
    blender_window.redraw_ms(1)
    for _ in range(rounds):
        for name in names:
            change(name)
            before = (stats["batch_builds"], stats["texture_uploads"])
            times[name].append(blender_window.redraw_ms(1))
            uploads[name] += stats["batch_builds"] - before[0] + stats["texture_uploads"] - before[1]
    blender_window.set_layer_view(False)
    for name in names:
        result[f"{name}_ms"] = _median(times[name])
        result[f"{name}_uploads"] = uploads[name]
    result["times_ms"] = times
    import shutil

    shutil.rmtree(textures, ignore_errors=True)
    return result


def profile_frames(frames):
    """Python function calls per layer-view frame and the top entries of a cProfile."""
    blender_window.set_layer_view(True)
    blender_window.redraw_ms(1)  # warm
    profiler = cProfile.Profile()
    profiler.enable()
    blender_window.redraw_ms(frames)
    profiler.disable()
    stats = pstats.Stats(profiler)
    calls = stats.total_calls / frames
    # time spent running Python code itself (tottime of Python functions, not of the gpu module's
    # C methods, where llvmpipe does its rasterizing)
    python_ms = sum(v[2] for k, v in stats.stats.items() if k[0] != "~") * 1000.0 / frames
    rows = sorted(stats.stats.items(), key=lambda item: -item[1][3])[:12]
    top = [
        {"function": f"{os.path.basename(k[0])}:{k[1]}({k[2]})", "calls": v[1], "cumulative_ms": v[3] * 1000.0}
        for k, v in rows
    ]
    blender_window.set_layer_view(False)
    return {"calls_per_frame": calls, "python_ms_per_frame": python_ms, "top": top}


def run():
    results = {"frames": ARGS.frames}
    try:
        results.update(blender_window.strata_in_full_view(ARGS.build))
        window, area, region = blender_window.largest_view3d()
        space = area.spaces.active
        space.overlay.show_overlays = True
        r3d = space.region_3d
        from mathutils import Euler

        r3d.view_perspective = "PERSP"
        r3d.view_rotation = Euler((0.45, 0.0, 0.35)).to_quaternion()
        r3d.view_location = (0.0, 0.0, 0.0)
        print(f"bench_viewport: region {region.width} x {region.height}, {results['gpu']}")

        if ARGS.interactivity or ARGS.spheres:
            if ARGS.interactivity:
                results["interactivity"] = measure_interactivity(ARGS.frames)
                print("bench_viewport: interactivity", json.dumps(results["interactivity"]))
            else:
                results["spheres"] = measure_spheres(ARGS.frames)
            if ARGS.out:
                with open(ARGS.out, "w", encoding="utf-8") as handle:
                    json.dump(results, handle, indent=1)
            blender_window.exit_blender(0)
            return

        clear_scene()
        add_plates(0)
        blender_window.set_layer_view(True)
        distances = {}
        for target in (0.75,) if ARGS.profile_only or ARGS.section else (0.5, 0.75, 1.0):
            distances[target], got = distance_for(min(target, 0.9999))
            print(f"bench_viewport: coverage {target:.0%}: distance {distances[target]:.3f}, measured {got:.4f}")
        blender_window.set_layer_view(False)
        results["distances"] = {str(k): v for k, v in distances.items()}

        if ARGS.section:
            clear_scene()
            add_plates(2)
            r3d.view_distance = distances[0.75]
            row = {"detail": 2, "triangles": 744480, "coverage": 0.75, "layers": 3}
            row.update(measure_section(ARGS.frames))
            results["section"] = row
            print("bench_viewport: section", json.dumps(row))
            if ARGS.out:
                with open(ARGS.out, "w", encoding="utf-8") as handle:
                    json.dump(results, handle, indent=1)
            blender_window.exit_blender(0)
            return

        details = () if ARGS.profile_only else (0,) if ARGS.quick else (0, 1, 2)
        rows = []
        for detail in details:
            clear_scene()
            add_plates(detail)
            for target in (0.5, 0.75, 1.0):
                r3d.view_distance = distances[target]
                row = {"detail": detail, "triangles": (46530, 186120, 744480)[detail], "coverage": target, "layers": 3}
                row.update(measure_modes(ARGS.frames))
                rows.append(row)
                print("bench_viewport:", json.dumps(row))
        results["lod"] = rows

        layer_rows = []
        detail = 0 if ARGS.quick else 1
        r3d.view_distance = distances[0.75]
        for sets in () if ARGS.profile_only else (1, 2, 3):
            clear_scene()
            add_plates(detail, sets)
            row = {"detail": detail, "layers": 3 * sets, "coverage": 0.75}
            row.update(measure_modes(ARGS.frames))
            layer_rows.append(row)
            print("bench_viewport:", json.dumps(row))
        results["layer_count"] = layer_rows

        profiles = {}
        r3d.view_distance = distances[0.75]
        for detail in (0,) if ARGS.quick else (0, 2):
            clear_scene()
            add_plates(detail)
            profiles[str(detail)] = profile_frames(ARGS.frames)
            print(f"bench_viewport: profile detail {detail}: {profiles[str(detail)]['calls_per_frame']:.0f} calls/frame, "
                  f"{profiles[str(detail)]['python_ms_per_frame']:.2f} ms Python per frame")
            for entry in profiles[str(detail)]["top"]:
                print(f"    {entry['cumulative_ms']:9.1f} ms {entry['calls']:6d}  {entry['function']}")
        results["profile"] = profiles
        results["error"] = sys.modules["strata.viewport"].error_message()
        if ARGS.out:
            with open(ARGS.out, "w", encoding="utf-8") as handle:
                json.dump(results, handle, indent=1)
        code = 0
    except Exception:
        traceback.print_exc()
        code = 1
    blender_window.exit_blender(code)


blender_window.start("bench_viewport", run)

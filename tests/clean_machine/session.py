"""A new user's first session with the zip, in one bpy module, checked and timed.

    PYTHON session.py --zip build/strata-<version>-linux_x64.zip --out DIR [--hidden LIB ...]
    PYTHON session.py --staged build/strata --out DIR        # a legacy add-on folder instead
    (--any-libraries: skip the check of where the libraries came from, for a baseline build)

Installs the zip the way Install from Disk does (into empty user folders of a temporary home),
imports the add-on with its compiled core, adds the sample vessel, makes its layers, renders the
layer view to DIR/layer_view.png and exports the print into DIR/print/. Checks what a user
would: the render is not blank, the print files are there, and every library the core loaded
came from the add-on's own folder or the allow-list, never from the system's OpenImageIO or GMP.
``--hidden`` names libraries that must not load at all (tests/clean_machine/run.py hides them).
Prints one line ``SESSION {json}`` with the timings (seconds) and exits 0, or 1 with the reason.
"""

import argparse
import ctypes
import importlib
import json
import os
import sys
import tempfile
import time

EXTENSION = "bl_ext.user_default.strata"
ALLOWED = ("libc.so", "libm.so", "libpthread.so", "libdl.so", "librt.so", "libgcc_s.so", "libstdc++.so", "libz.so",
           "ld-linux-x86-64.so")


def fail(message):
    print(f"SESSION FAILED: {message}", flush=True)
    sys.stdout.flush()
    os._exit(1)


def parse_args():
    parser = argparse.ArgumentParser(prog="session.py")
    parser.add_argument("--zip")
    parser.add_argument("--staged")
    parser.add_argument("--out", required=True)
    parser.add_argument("--hidden", nargs="*", default=[])
    parser.add_argument("--any-libraries", action="store_true",
                        help="skip the check of where the libraries came from (a baseline build that links the system's)")
    args = parser.parse_args()
    if bool(args.zip) == bool(args.staged):
        parser.error("give --zip or --staged")
    return args


def isolate_user_folders():
    home = tempfile.mkdtemp(prefix="strata_session_home_")
    for variable, name in (("BLENDER_USER_CONFIG", "config"), ("BLENDER_USER_SCRIPTS", "scripts"),
                           ("BLENDER_USER_RESOURCES", "resources"), ("BLENDER_USER_EXTENSIONS", "extensions")):
        os.environ[variable] = os.path.join(home, name)


def loaded_libraries():
    with open("/proc/self/maps", encoding="utf-8") as handle:
        return sorted({line.split()[-1] for line in handle if ".so" in line.split()[-1]})


def main():
    args = parse_args()
    for library in args.hidden:  # the namespace really hides it: a plain load must fail
        try:
            ctypes.CDLL(library)
        except OSError:
            continue
        fail(f"{library} still loads: the clean machine is not clean")
    isolate_user_folders()
    started = time.perf_counter()
    import bpy
    import addon_utils

    times = {"bpy": time.perf_counter() - started}
    if args.zip:
        result = bpy.ops.extensions.package_install_files(filepath=os.path.abspath(args.zip), repo="user_default",
                                                          enable_on_install=False)
        if result != {"FINISHED"}:
            fail(f"installing {args.zip} gave {result}")
        name = EXTENSION
    else:
        sys.path.insert(0, os.path.dirname(os.path.abspath(args.staged)))
        name = os.path.basename(os.path.abspath(args.staged))
    started = time.perf_counter()
    try:
        package = importlib.import_module(name)  # imports _strata first, then the add-on's modules
    except Exception as error:  # noqa: BLE001 - the reason is the result
        fail(f"importing the add-on raised {type(error).__name__}: {error}")
    times["import"] = time.perf_counter() - started
    if not hasattr(package, "_strata"):
        fail("the compiled core did not load: " + " ".join(getattr(package, "unavailable").problem()))
    if addon_utils.enable(name, default_set=True) is None:
        fail(f"enabling {name} failed")
    folder = os.path.dirname(os.path.abspath(package.__file__))
    # Blender's own bundled libraries (its OpenImageIO 3.0): beside its program, or in the bpy module's venv
    blender_own = os.path.dirname(bpy.app.binary_path) if bpy.app.binary_path else sys.prefix
    loaded = [] if args.any_libraries else loaded_libraries()
    for path in loaded:
        base = os.path.basename(path)
        if ("OpenImageIO" in base or "libgmp" in base or "libmpfr" in base) and not (
                path.startswith(folder) or path.startswith(blender_own)):
            fail(f"the core loaded {path} from the system, not from {folder}")
    if not args.any_libraries and not any(p.startswith(folder) and "libOpenImageIO" in p for p in loaded):
        fail(f"the core did not load the OpenImageIO shipped in {folder}")

    scene = bpy.context.scene
    for collection in (bpy.data.objects, bpy.data.meshes, bpy.data.materials, bpy.data.cameras):
        for item in list(collection):
            collection.remove(item)
    started = time.perf_counter()
    bpy.ops.strata.add_sample_artifact(kind="VESSEL")
    meshes = [o for o in scene.objects if o.type == "MESH"]
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj in meshes)
    bpy.context.view_layer.objects.active = meshes[0]
    if bpy.ops.strata.make_layers() != {"FINISHED"}:
        fail("Make Layers did not finish")
    times["sample_and_layers"] = time.perf_counter() - started
    from mathutils import Vector

    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(camera)
    camera.location = Vector((-0.62, -0.88, 0.62))
    camera.rotation_euler = (Vector((0.0, 0.0, 0.33)) - camera.location).to_track_quat("-Z", "Y").to_euler()
    scene.camera = camera
    scene.render.resolution_x = scene.render.resolution_y = 512

    os.makedirs(args.out, exist_ok=True)
    png = os.path.abspath(os.path.join(args.out, "layer_view.png"))
    started = time.perf_counter()
    if bpy.ops.strata.render_layer_view(filepath=png) != {"FINISHED"}:
        fail("Render Layer View did not finish")
    times["render"] = time.perf_counter() - started
    image = bpy.data.images.load(png)
    pixels = list(image.pixels)
    if image.size[0] != 512 or len(set(round(v, 3) for v in pixels[0::4])) < 10:
        fail(f"the layer view {png} is blank or of the wrong size {tuple(image.size)}")

    print_dir = os.path.abspath(os.path.join(args.out, "print"))
    started = time.perf_counter()
    if bpy.ops.strata.export_print(directory=print_dir) != {"FINISHED"}:
        fail("Export Print did not finish")
    times["export"] = time.perf_counter() - started
    files = sorted(os.listdir(print_dir))
    for suffix in (".stl", ".3mf", "report.json"):
        if not any(f.endswith(suffix) and os.path.getsize(os.path.join(print_dir, f)) > 0 for f in files):
            fail(f"the print export wrote no {suffix} file: {files}")
    print("SESSION " + json.dumps({"blender": bpy.app.version_string, "times": times, "print_files": len(files)}),
          flush=True)
    sys.stderr.flush()
    os._exit(0)  # the bpy 4.2 module crashes while exiting after registering add-ons (tests/blender/runner.py)


if __name__ == "__main__":
    main()

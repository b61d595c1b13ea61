"""Shared pieces of the Blender-side benchmarks (run inside Blender with --python)."""

import os
import statistics
import sys
import time


def median_time(function, repeat):
    """Median wall time in seconds of ``repeat`` calls of ``function``."""
    times = []
    for _ in range(repeat):
        started = time.perf_counter()
        function()
        times.append(time.perf_counter() - started)
    return statistics.median(times)


def enable_staged_addon(build_dir):
    """Enables the add-on staged in ``build_dir``/strata (the one the tests use)."""
    import addon_utils

    sys.path.insert(0, os.path.abspath(build_dir))
    if addon_utils.enable("strata", default_set=True) is None:
        raise SystemExit(f"the strata add-on in {build_dir} failed to enable (was it built?)")


def rss_mb():
    """This process's resident memory now, in MB (Linux)."""
    return _status_mb("VmRSS:")


def peak_rss_mb():
    """This process's peak resident memory since the last reset_peak_rss(), in MB (Linux)."""
    return _status_mb("VmHWM:")


def reset_peak_rss():
    """Starts the kernel's peak RSS (VmHWM) again from the current RSS."""
    with open("/proc/self/clear_refs", "w", encoding="ascii") as refs:
        refs.write("5")


def _status_mb(field):
    with open("/proc/self/status", encoding="ascii") as status:
        for line in status:
            if line.startswith(field):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def peak_over(function):
    """(result, peak MB over the RSS before the call) of ``function()``."""
    base = rss_mb()
    reset_peak_rss()
    result = function()
    return result, peak_rss_mb() - base


def plates_as_layers():
    """An empty file's scene with the paper's three plates at 744,480 triangles (detail 2), made
    layers; returns the layers, outermost first."""
    import bpy
    from strata import bridge

    for collection in (bpy.data.objects, bpy.data.meshes, bpy.data.materials, bpy.data.images):
        for item in list(collection):
            collection.remove(item)
    scene = bpy.context.scene
    bpy.ops.strata.add_sample_artifact(kind="PLATES", detail=2)
    layers = [o for o in scene.objects if o.type == "MESH"]
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj in layers)
    bpy.context.view_layer.objects.active = layers[0]
    bpy.ops.strata.make_layers()
    return bridge.layer_objects(scene)


def painted_image(name, texels, size, folder):
    """A ``size``² base-colour image of ``texels``: as a scan's texture is, a PNG file (8 bits a
    channel) in ``folder``, loaded as Blender loads it; with ``folder`` None an image made in
    Blender (no file: the gatherer reads its float pixels)."""
    import bpy

    image = bpy.data.images.new(name, width=size, height=size, alpha=True)
    image.pixels.foreach_set(texels)
    if folder is None:
        return image
    path = os.path.join(folder, f"{name}.png")
    image.filepath_raw, image.file_format = path, "PNG"
    image.save()
    bpy.data.images.remove(image)
    image = bpy.data.images.load(path)
    image.size[0]  # loaded, as the viewport or the material preview has it in a session
    return image


def uv_sphere(name, segments, rings, radius, smooth):
    """A UV sphere object, linked to the scene, with the faces of Blender's (``segments`` around,
    ``rings`` from pole to pole: a triangle fan at each pole, quads between, 2 x segments x
    (rings - 1) triangles) and a UV map that unrolls it (u around, v pole to pole). Built from
    arrays: ``mesh.primitive_uv_sphere_add`` takes 19 s for 248K triangles in Blender 3.4 and
    grows faster than its size, too slow for a 4M-triangle layer."""
    import bpy
    import numpy as np

    s, r = segments, rings
    theta = np.pi * np.arange(1, r) / r  # the rings between the poles
    phi = 2.0 * np.pi * np.arange(s) / s
    ring = np.stack([np.outer(np.sin(theta), np.cos(phi)), np.outer(np.sin(theta), np.sin(phi)),
                     np.repeat(np.cos(theta), s).reshape(r - 1, s)], axis=-1).reshape(-1, 3)
    positions = np.concatenate([[[0.0, 0.0, 1.0]], ring, [[0.0, 0.0, -1.0]]]) * radius
    bottom = 1 + (r - 1) * s
    i = np.arange(s)
    nxt = (i + 1) % s

    def at(j, k):  # vertex of ring j (1 .. r - 1) and segment k
        return 1 + (j - 1) * s + k

    # corners outward (counter-clockwise seen from outside), with their (u, v)
    top = np.stack([np.zeros(s, dtype=np.int64), at(1, i), at(1, nxt)], axis=1)
    top_uv = np.stack([np.stack([(i + 0.5) / s, np.ones(s)], 1), np.stack([i / s, np.full(s, 1 - 1 / r)], 1),
                       np.stack([(i + 1) / s, np.full(s, 1 - 1 / r)], 1)], axis=1)
    j = np.arange(1, r - 1).repeat(s)
    k = np.tile(i, r - 2)
    kn = (k + 1) % s
    quads = np.stack([at(j, k), at(j + 1, k), at(j + 1, kn), at(j, kn)], axis=1)
    u0, u1, v0, v1 = k / s, (k + 1) / s, 1 - j / r, 1 - (j + 1) / r
    quad_uv = np.stack([np.stack([u0, v0], 1), np.stack([u0, v1], 1), np.stack([u1, v1], 1),
                        np.stack([u1, v0], 1)], axis=1)
    low = np.stack([at(r - 1, i), np.full(s, bottom), at(r - 1, nxt)], axis=1)
    low_uv = np.stack([np.stack([i / s, np.full(s, 1 / r)], 1), np.stack([(i + 0.5) / s, np.zeros(s)], 1),
                       np.stack([(i + 1) / s, np.full(s, 1 / r)], 1)], axis=1)
    corners = np.concatenate([top.ravel(), quads.ravel(), low.ravel()])
    uvs = np.concatenate([top_uv.reshape(-1, 2), quad_uv.reshape(-1, 2), low_uv.reshape(-1, 2)])
    sizes = np.concatenate([np.full(s, 3), np.full(len(quads), 4), np.full(s, 3)])

    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(positions))
    mesh.vertices.foreach_set("co", positions.astype(np.float32).ravel())
    mesh.loops.add(len(corners))
    mesh.loops.foreach_set("vertex_index", corners.astype(np.int32))
    mesh.polygons.add(len(sizes))
    mesh.polygons.foreach_set("loop_start", (np.cumsum(sizes) - sizes).astype(np.int32))
    mesh.polygons.foreach_set("loop_total", sizes.astype(np.int32))
    mesh.polygons.foreach_set("use_smooth", np.full(len(sizes), smooth))
    mesh.uv_layers.new(name="UVMap").data.foreach_set("uv", uvs.astype(np.float32).ravel())
    mesh.update(calc_edges=True)
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def nested_spheres(texture_size, textures, segments=352, count=3, smooth=False, as_layers=True):
    """Issue 18's scene in an emptied file: three nested UV spheres of 247,808 triangles each
    (743,424 in all; ``segments`` around and ``segments`` + 1 rings: 2 x segments² triangles per
    sphere; uv_sphere), radii 1.0 down to 0.6 (``count`` spheres evenly between them), the
    outer one with a ``texture_size``² base-colour image (painted_image: a PNG file in
    ``textures``), the second one tinted at 0.4, PBR shading, a camera looking at them; flat
    shaded as Blender makes them, or ``smooth`` (as scans are); made layers in that order unless
    ``as_layers`` is False (then the caller makes them, as a user would); returns the spheres,
    outermost first."""
    import bpy
    from strata import _strata

    for collection in (bpy.data.objects, bpy.data.meshes, bpy.data.materials, bpy.data.images):
        for item in list(collection):
            collection.remove(item)
    scene = bpy.context.scene
    spheres = []
    for index in range(count):
        radius = 1.0 - 0.4 * index / max(count - 1, 1)
        obj = uv_sphere(f"Sphere {index}", segments, segments + 1, radius, smooth)
        obj.strata.is_layer = as_layers
        obj.strata.layer_index = index
        material = bpy.data.materials.new(f"Layer {index}")
        material.use_nodes = True
        obj.data.materials.append(material)
        spheres.append(obj)
    image = painted_image("Paint", _strata.sample_texture("BASE_COLOR", texture_size, texture_size), texture_size,
                          textures)
    tree = spheres[0].data.materials[0].node_tree
    node = tree.nodes.new("ShaderNodeTexImage")
    node.image = image
    bsdf = next(n for n in tree.nodes if n.type == "BSDF_PRINCIPLED")
    tree.links.new(node.outputs["Color"], bsdf.inputs["Base Color"])
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    camera.location = (0.0, -4.0, 0.8)
    camera.rotation_euler = (1.37, 0.0, 0.0)
    scene.collection.objects.link(camera)
    scene.camera = camera
    scene.strata.shading = "PBR"
    spheres[1].strata.tint_strength = 0.4
    return spheres


def add_texture_arguments(parser):
    parser.add_argument("--texture", type=int, default=4096)
    parser.add_argument("--generated-textures", action="store_true",
                        help="images made in Blender, without files (default: PNG files, as scans have)")


def textured_plates(texture, folder=None):
    """The paper's three plates at 744,480 triangles made layers, a ``texture``² base-colour image
    per layer (painted_image: PNG files in ``folder``), two rotated, non-uniformly scaled
    windows, inset 4 mm; returns (layers, windows)."""
    import bpy
    from mathutils import Matrix
    from strata import _strata

    scene = bpy.context.scene
    layers = plates_as_layers()
    texels = _strata.sample_texture("BASE_COLOR", texture, texture)
    for obj in layers:
        image = painted_image(f"{obj.name} Paint", texels, texture, folder)
        material = obj.material_slots[0].material
        tree = material.node_tree
        node = tree.nodes.new("ShaderNodeTexImage")
        node.image = image
        bsdf = next(n for n in tree.nodes if n.type == "BSDF_PRINCIPLED")
        tree.links.new(node.outputs["Color"], bsdf.inputs["Base Color"])
    boxes = [((0.08, 0.03, 0.04), (0.06, 0.05, 0.03), 0.35), ((-0.12, -0.05, 0.03), (0.05, 0.04, 0.04), -0.5)]
    windows = []
    for i, (centre, half, angle) in enumerate(boxes):
        window = bpy.data.objects.new(f"Window {i}", None)
        window.empty_display_type = "CUBE"
        window.matrix_world = Matrix.Translation(centre) @ Matrix.Rotation(angle, 4, "Z") @ Matrix.Diagonal((*half, 1))
        scene.collection.objects.link(window)
        window.strata.is_window = True
        windows.append(window)
    scene.strata.inset = 0.004
    return layers, windows

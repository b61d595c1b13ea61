"""The bad-input matrix: every row is one bad input, fed through the real operators or the
native calls, with the message fragment the user must see.

For every row the test checks the message (a clear error naming the problem, never a crash),
that the scene and the user's files are untouched (objects, meshes, images, and the files
given as input keep their content), that no partial output is left (the output folder does
not exist after a failed export or render), and that Blender still responds afterwards. A
row whose expected fragment is OK must succeed (a limit case that is valid). docs/hardening.md
lists the same rows.
"""

import array
import hashlib
import math
import os
import resource
import shutil
import signal
import threading
import unittest

import bpy

from helpers import add_cube, reset_scene, temp_dir
from strata import _strata

OK = "OK"

# id, what is fed, expected fragment of the message (OK = must succeed)
CASES = [
    # meshes
    ("empty_mesh_layer", "export of a layer whose mesh has no vertices", "has no triangles"),
    ("one_vertex_layer", "export of a layer with 1 vertex and no faces", "has no triangles"),
    ("two_vertex_layer", "export of a layer with 2 vertices and one edge", "has no triangles"),
    ("index_out_of_range", "mesh_check with a triangle using vertex 3 of 3", "uses vertex 3 but there are 3 vertices"),
    ("negative_index", "mesh_check with a triangle using vertex -1", "uses vertex -1"),
    ("huge_index_2_31", "mesh_check with vertex index 2^31 - 1", "uses vertex 2147483647"),
    ("huge_face_2_31", "prepare_mesh with a face of 2^31 - 1 corners", "face 0 has loops 0..2147483647"),
    ("huge_count_2_31_size", "export_print with a base colour of 2^31 x 1 pixels",
     "layers[0] ('Layer').base_color[1]: must be a whole number from 0 to 2147483647, got 2147483648"),
    ("ragged_buffer", "positions with 4 floats (not a multiple of 3)", "not a whole number of 3-value elements"),
    ("nan_vertex_export", "export of a layer with a NaN vertex", "non-finite coordinate"),
    ("inf_vertex_render", "render of a layer with an infinite vertex", "non-finite coordinate"),
    ("nan_vertex_native_export", "export_print of a mesh with a NaN vertex", "non-finite coordinate"),
    ("open_layer_export", "export of an open (non-closed) layer", "is not closed"),
    ("no_layers_export", "Export Transparent Print with no layers in the scene", "There are no layers"),
    # windows
    ("zero_scale_window", "export with a window empty of scale 0 on one axis", "flat or has zero scale"),
    ("nan_window_matrix", "export_print with a NaN window matrix", "windows[0][0]: must be a finite number, got nan"),
    ("projective_window", "export_print with a window whose bottom row is not 0 0 0 1", "not affine"),
    ("too_many_windows", "export_print with 65 windows", "windows: holds 65"),
    ("too_many_render_layers", "render of 65 layers", "layers: holds 65 layer dicts; at most 64 are supported"),
    ("nan_view_matrix", "render with a NaN view matrix", "view_matrix[0]: must be a finite number, got nan"),
    # textures and images
    ("texture_0x0", "export_print with a 0 x 0 base colour", "is empty"),
    ("texture_1x1", "export_print with a 1 x 1 base colour (valid)", OK),
    ("texture_65536_export", "export_print with a base colour claiming 65536 x 65536 (tiny buffer)", "16.0 GiB"),
    ("texture_65536_render", "render asked for 65536 x 65536 pixels", "16.0 GiB"),
    ("texture_65536_height", "height_to_normal asked for 65536 x 65536", "GiB"),
    ("render_over_pixel_limit", "render of 16384 x 16385 pixels (each side allowed, 2^28 pixels exceeded)", "256 Mpixels"),
    ("render_operator_no_camera", "Render Layer View (camera) in a scene without a camera", "has no active camera"),
    ("texture_buffer_short", "export_print with fewer base-colour pixels than width x height", "but 2 x 2 needs 4"),
    ("texture_nan_uv", "export_print of a mesh with a NaN UV", "not a finite value"),
    ("texture_nan_texels", "export of a layer whose base-colour image has NaN texels (valid: written as 0)", OK),
    ("uv_out_of_range", "export_print of a mesh with UVs of 1e6 (valid: they repeat)", OK),
    ("truncated_png", "height_file_to_normal of a PNG cut in half", "cannot read image"),
    ("truncated_jpeg", "height_file_to_normal of a JPEG cut in half", "cannot read image"),
    ("truncated_exr", "height_file_to_normal of an EXR cut in half", "cannot read image"),
    ("corrupt_png", "height_file_to_normal of a PNG signature followed by garbage", "cannot read image"),
    ("empty_image_file", "height_file_to_normal of a 0-byte .png", "cannot read image"),
    ("missing_image_file", "height_file_to_normal of a file that does not exist", "cannot read image"),
    ("corrupt_texture_import", "Import Layered Artifact whose base-colour PNG is truncated", "not a readable image"),
    ("corrupt_rti", "rti_read of a PTM header claiming 99999 x 99999", "is not valid"),
    ("corrupt_volume", "volume_layers of a MetaImage with a non-numeric HeaderSize", "HeaderSize"),
    # output folders and paths
    ("read_only_folder", "export into a folder on a read-only file system", "cannot create the export folder"),
    ("full_disk", "export when the disk is full (writes fail with EFBIG)", "cannot write"),
    ("render_read_only_path", "write_render into a read-only file system", "cannot write image"),
    ("folder_is_a_file", "export into a path that is an existing file", "export folder"),
    ("unicode_paths", "export and image read under a path with spaces and non-ASCII (valid)", OK),
    # concurrency and cancel
    ("layer_deleted_during_export", "a layer object deleted while the native export runs (valid)", OK),
    ("esc_export", "Esc (Progress.cancel) during export_print", "cancelled"),
    ("esc_validate", "Esc during validate_layers", "cancelled"),
    ("esc_nesting", "Esc during nesting_order", "cancelled"),
    ("esc_render", "Esc during render", "cancelled"),
    ("esc_clip_export_operator", "Esc during the Export operator's native call (worker thread)", "cancelled"),
]

IDENTITY = [1.0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 1.0]
HALF_WINDOW = [1.0, 0, 0, 1.0, 0, 1.0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 1.0]  # x from 0 to 2: half of cube_mesh()


def f32(*values):
    return array.array("f", values)


def i32(*values):
    return array.array("i", values)


TRIANGLE = {"positions": f32(0, 0, 0, 1, 0, 0, 0, 1, 0), "tri_vertices": i32(0, 1, 2)}


def cube_mesh():
    """A closed unit cube as a mesh dict (12 triangles, outward)."""
    p = f32(*[c for v in [(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)] for c in v])
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    t = i32(*[i for a, b, c, d in quads for i in (a, b, c, a, c, d)])
    return {"positions": p, "tri_vertices": t}


def uv_cube_mesh():
    """cube_mesh() with one UV per triangle corner (each face a unit square)."""
    mesh = cube_mesh()
    corners = len(mesh["tri_vertices"])
    square = [(0, 0), (1, 0), (1, 1), (0, 0), (1, 1), (0, 1)]
    mesh["tri_loops"] = i32(*range(corners))
    mesh["loop_uvs"] = f32(*[c for i in range(corners) for c in square[i % 6]])
    return mesh


def scene_fingerprint():
    """What a user would notice changing: objects, their meshes and transforms, images' pixels."""
    rows = []
    for obj in sorted(bpy.data.objects, key=lambda o: o.name):
        row = [obj.name, obj.type, tuple(round(v, 6) for v in obj.matrix_world[0])]
        if obj.type == "MESH":
            data = obj.data
            co = array.array("f", [0.0]) * (len(data.vertices) * 3)
            data.vertices.foreach_get("co", co)
            row += [len(data.vertices), len(data.polygons), hashlib.sha1(co.tobytes()).hexdigest()]
        rows.append(tuple(row))
    for image in sorted(bpy.data.images, key=lambda i: i.name):
        pixels = array.array("f", [0.0]) * (image.size[0] * image.size[1] * image.channels)
        if len(pixels):
            image.pixels.foreach_get(pixels)
        rows.append((image.name, tuple(image.size), hashlib.sha1(pixels.tobytes()).hexdigest()))
    return rows


def file_digest(path):
    with open(path, "rb") as handle:
        return hashlib.sha1(handle.read()).hexdigest()


def layer_object(name, vertices, faces=(), edges=(), layer_index=0):
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(list(vertices), list(edges), list(faces))
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    obj.strata.is_layer = True
    obj.strata.layer_index = layer_index
    return obj


def window_empty(name="Window", scale=(0.5, 0.5, 0.5)):
    window = bpy.data.objects.new(name, None)
    window.empty_display_type = "CUBE"
    window.location = (1.0, 0.0, 0.0)
    window.scale = scale
    bpy.context.scene.collection.objects.link(window)
    window.strata.is_window = True
    return window


def message_of(call):
    """Runs call(); returns the error message (operators' ERROR reports arrive as RuntimeError,
    native refusals as strata.Error / strata.Cancelled), or OK when it succeeded."""
    try:
        call()
    except (RuntimeError, OverflowError, _strata.Error, _strata.Cancelled) as error:
        return f"{type(error).__name__}: {error}"
    return OK


class BadInputMatrix(unittest.TestCase):
    """One test per CASES row (generated below)."""

    def setUp(self):
        reset_scene()
        self.folder = temp_dir("badinput")
        self.out = os.path.join(self.folder, "out")  # must not exist after a failed call
        self.inputs = []  # user files fed to the case: must keep their content

    def tearDown(self):
        shutil.rmtree(self.folder, ignore_errors=True)

    def user_file(self, name, data):
        path = os.path.join(self.folder, name)
        with open(path, "wb") as handle:
            handle.write(data)
        self.inputs.append((path, file_digest(path)))
        return path

    def export_op(self):
        return lambda: bpy.ops.strata.export_print(directory=self.out)

    def run_case(self, case_id, expected):
        action = getattr(self, "case_" + case_id)()  # builds the scene and the inputs
        bpy.context.view_layer.update()  # world matrices as the operators will see them
        before = scene_fingerprint()
        message = message_of(action)
        print(f"bad-input {case_id}: {message}")
        if expected == OK:
            self.assertEqual(message, OK, f"{case_id} must succeed")
        else:
            self.assertNotEqual(message, OK, f"{case_id} must be refused")
            self.assertIn(expected.lower(), message.lower())
            self.assertFalse(os.path.exists(self.out), f"{case_id} left partial output in {self.out}")
        if not getattr(self, "changes_scene", False):
            self.assertEqual(scene_fingerprint(), before, f"{case_id} changed the scene")
        for path, digest in self.inputs:
            self.assertEqual(file_digest(path), digest, f"{case_id} changed the user's file {path}")
        # still responsive: an ordinary operator works and the add-on still answers
        bpy.ops.mesh.primitive_cube_add(size=0.1)
        bpy.data.objects.remove(bpy.context.active_object)
        self.assertEqual(_strata.mesh_check(**TRIANGLE)["triangle_count"], 1)

    # --- meshes
    def case_empty_mesh_layer(self):
        layer_object("Empty", [])
        return self.export_op()

    def case_one_vertex_layer(self):
        layer_object("Dot", [(0, 0, 0)])
        return self.export_op()

    def case_two_vertex_layer(self):
        layer_object("Edge", [(0, 0, 0), (1, 0, 0)], edges=[(0, 1)])
        return self.export_op()

    def case_index_out_of_range(self):
        return (lambda: _strata.mesh_check(TRIANGLE["positions"], i32(0, 1, 3)))

    def case_negative_index(self):
        return (lambda: _strata.mesh_check(TRIANGLE["positions"], i32(0, -1, 2)))

    def case_huge_index_2_31(self):
        return (lambda: _strata.mesh_check(TRIANGLE["positions"], i32(0, 1, 2**31 - 1)))

    def case_huge_face_2_31(self):
        return (lambda: _strata.prepare_mesh(TRIANGLE["positions"], i32(0, 1, 2), i32(0), i32(2**31 - 1)))

    def native_export(self, mesh=None, windows=None, base_color=None):
        """_strata.export_print of one layer (the unit cube unless `mesh`) into self.out."""
        layer = {"name": "Layer", "mesh": mesh or cube_mesh()}
        if base_color is not None:
            layer["base_color"] = base_color
        return lambda: _strata.export_print([layer], [HALF_WINDOW] if windows is None else windows, self.out)

    def case_huge_count_2_31_size(self):
        return self.native_export(base_color=(f32(0, 0, 0, 0), 2**31, 1))

    def case_ragged_buffer(self):
        return (lambda: _strata.mesh_check(f32(0, 0, 0, 1), i32()))

    def case_nan_vertex_export(self):
        add_cube("Layer", layer_index=0).data.vertices[0].co = (math.nan, 0.0, 0.0)
        return self.export_op()

    def case_inf_vertex_render(self):
        mesh = {"positions": f32(math.inf, 0, 0, 1, 0, 0, 0, 1, 0), "tri_vertices": i32(0, 1, 2)}
        return (lambda: _strata.render([{"mesh": mesh}], IDENTITY, IDENTITY, 4, 4))

    def case_nan_vertex_native_export(self):
        mesh = cube_mesh()
        mesh["positions"][0] = math.nan
        return self.native_export(mesh)

    def case_open_layer_export(self):
        cube = add_cube("Open", layer_index=0)
        import bmesh

        bm = bmesh.new()
        bm.from_mesh(cube.data)
        bm.faces.ensure_lookup_table()
        bmesh.ops.delete(bm, geom=[bm.faces[0]], context="FACES_ONLY")
        bm.to_mesh(cube.data)
        bm.free()
        return self.export_op()

    def case_no_layers_export(self):
        add_cube("NotALayer")
        return self.export_op()

    # --- windows
    def case_zero_scale_window(self):
        add_cube("Layer", layer_index=0)
        window_empty(scale=(0.0, 0.5, 0.5))
        return self.export_op()

    def case_nan_window_matrix(self):
        return self.native_export(windows=[[math.nan] + IDENTITY[1:]])

    def case_projective_window(self):
        return self.native_export(windows=[IDENTITY[:12] + [0.5, 0, 0, 1]])

    def case_too_many_windows(self):
        return self.native_export(windows=[IDENTITY] * 65)

    def case_too_many_render_layers(self):
        return (lambda: _strata.render([{"mesh": TRIANGLE}] * 65, IDENTITY, IDENTITY, 4, 4))

    def case_nan_view_matrix(self):
        return (lambda: _strata.render([{"mesh": TRIANGLE}], [math.nan] * 16, IDENTITY, 4, 4))

    # --- textures and images
    def case_texture_0x0(self):
        return self.native_export(base_color=(f32(), 0, 0))

    def case_texture_1x1(self):
        def action():
            report = self.native_export(uv_cube_mesh(), base_color=(f32(0.5, 0.5, 0.5, 1), 1, 1))()
            self.assertEqual(report["layers"][0]["texture_size"][0], 1)
            shutil.rmtree(self.out)

        return action

    def case_texture_65536_export(self):
        return self.native_export(base_color=(f32(0, 0, 0, 0), 65536, 65536))

    def case_texture_65536_render(self):
        return (lambda: _strata.render([{"mesh": TRIANGLE}], IDENTITY, IDENTITY, 65536, 65536))

    def case_texture_65536_height(self):
        return (lambda: _strata.height_to_normal(f32(0, 0, 0, 0), 65536, 65536, size_u=1.0, size_v=1.0))

    def case_render_over_pixel_limit(self):
        # refused before any buffer is allocated: the call returns at once
        return lambda: _strata.render([{"mesh": TRIANGLE}], IDENTITY, IDENTITY, 16384, 16385)

    def case_render_operator_no_camera(self):
        add_cube("Layer", layer_index=0)
        bpy.context.scene.camera = None
        return lambda: bpy.ops.strata.render_layer_view(use_camera=True, width=64, height=64)

    def case_texture_buffer_short(self):
        return self.native_export(base_color=(f32(0, 0, 0, 0), 2, 2))

    def case_texture_nan_uv(self):
        mesh = uv_cube_mesh()
        mesh["loop_uvs"][0] = math.nan
        return self.native_export(mesh, base_color=(f32(1, 1, 1, 1), 1, 1))

    def case_texture_nan_texels(self):
        cube = add_cube("Layer", layer_index=0)
        image = bpy.data.images.new("NaNs", 4, 4, alpha=True, float_buffer=True)
        image.pixels.foreach_set(array.array("f", [math.nan, math.inf, -math.inf, 1.0]) * 16)
        material = bpy.data.materials.new("Paint")
        material.use_nodes = True
        bsdf = next(n for n in material.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
        node = material.node_tree.nodes.new("ShaderNodeTexImage")
        node.image = image
        material.node_tree.links.new(node.outputs["Color"], bsdf.inputs["Base Color"])
        cube.data.materials.append(material)
        window_empty()

        def action():
            self.export_op()()
            self.assertTrue(any(name.endswith(".png") for name in os.listdir(self.out)))

        return action

    def case_uv_out_of_range(self):
        def action():
            mesh = uv_cube_mesh()
            mesh["loop_uvs"] = f32(*[1e6 * (i % 2) for i in range(len(mesh["loop_uvs"]))])
            report = self.native_export(mesh, base_color=(f32(1, 1, 1, 1) * 4, 2, 2))()
            self.assertEqual(report["layers"][0]["texture_size"][0], 2)
            shutil.rmtree(self.out)

        return action

    def _image_file(self, name, file_format, size=64):
        """An image file written by Blender (noise, so it does not compress to nothing)."""
        image = bpy.data.images.new(name, size, size, alpha=False, float_buffer=file_format == "OPEN_EXR")
        values = array.array("f", [((i * 7919) % 256) / 255.0 for i in range(size * size * 4)])
        image.pixels.foreach_set(values)
        path = os.path.join(self.folder, name)
        image.filepath_raw = path
        image.file_format = file_format
        image.save()
        bpy.data.images.remove(image)
        return path

    def _truncated(self, name, file_format):
        path = self._image_file(name, file_format)
        with open(path, "rb") as handle:
            data = handle.read()
        os.remove(path)
        path = self.user_file("cut_" + name, data[: len(data) // 2])
        return (lambda: _strata.height_file_to_normal(path, size_u=1.0, size_v=1.0))

    def case_truncated_png(self):
        return self._truncated("height.png", "PNG")

    def case_truncated_jpeg(self):
        return self._truncated("height.jpg", "JPEG")

    def case_truncated_exr(self):
        return self._truncated("height.exr", "OPEN_EXR")

    def case_corrupt_png(self):
        path = self.user_file("corrupt.png", b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 4)
        return (lambda: _strata.height_file_to_normal(path, size_u=1.0, size_v=1.0))

    def case_empty_image_file(self):
        path = self.user_file("empty.png", b"")
        return (lambda: _strata.height_file_to_normal(path, size_u=1.0, size_v=1.0))

    def case_missing_image_file(self):
        path = os.path.join(self.folder, "missing.png")
        return (lambda: _strata.height_file_to_normal(path, size_u=1.0, size_v=1.0))

    def case_corrupt_texture_import(self):
        example = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "data", "manifest_example")
        folder = os.path.join(self.folder, "artifact")
        shutil.copytree(example, folder)
        texture = os.path.join(folder, "textures", "paint_color.png")
        with open(texture, "rb") as handle:
            data = handle.read()
        with open(texture, "wb") as handle:
            handle.write(data[: len(data) // 2])
        self.inputs.append((texture, file_digest(texture)))
        return (lambda: bpy.ops.strata.import_artifact(filepath=os.path.join(folder, "manifest.json")))

    def case_corrupt_rti(self):
        path = self.user_file("huge.ptm", b"PTM_1.2\nPTM_FORMAT_LRGB\n99999\n99999\n1 1 1 1 1 1\n0 0 0 0 0 0\n")
        return (lambda: _strata.rti_read(path))

    def case_corrupt_volume(self):
        path = self.user_file("ct.mhd", b"NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nHeaderSize = lots\n"
                                        b"ElementDataFile = ct.raw\n")
        self.user_file("ct.raw", bytes(8))
        return (lambda: _strata.volume_layers(path, [0.5]))

    # --- output folders and paths
    def case_read_only_folder(self):
        add_cube("Layer", layer_index=0)
        self.out = "/proc/strata_export_test"
        return self.export_op()

    def case_full_disk(self):
        add_cube("Layer", layer_index=0)
        soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)

        def action():
            previous = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a full disk: writes fail, no signal
            resource.setrlimit(resource.RLIMIT_FSIZE, (200, hard))
            try:
                self.export_op()()
            finally:
                resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))
                signal.signal(signal.SIGXFSZ, previous)

        return action

    def case_render_read_only_path(self):
        self.out = "/proc/strata_render_test.png"
        return (lambda: _strata.write_render(self.out, f32(0, 0, 0, 1), 1, 1))

    def case_folder_is_a_file(self):
        add_cube("Layer", layer_index=0)
        blocker = self.user_file("blocker", b"a user's file")
        self.out = os.path.join(blocker, "out")
        return self.export_op()

    def case_unicode_paths(self):
        add_cube("Layer", layer_index=0)
        window_empty()
        self.out = os.path.join(self.folder, "Ünïcode folder 文字 ✓", "print out")
        path = self._image_file("höhe karte.png", "PNG", size=8)

        def action():
            self.export_op()()
            self.assertIn("report.json", os.listdir(self.out))
            result = _strata.height_file_to_normal(path, size_u=1.0, size_v=1.0)
            self.assertEqual((result["width"], result["height"]), (8, 8))

        return action

    # --- concurrency and cancel
    def case_layer_deleted_during_export(self):
        from strata import export

        add_cube("Outer", size=2.0, layer_index=0)
        inner = add_cube("Inner", size=1.0, layer_index=1)
        window_empty()
        self.changes_scene = True  # the deleted layer

        def action():
            arguments = export.export_arguments(bpy.context, self.out)
            outcome = {}

            def work():
                try:
                    outcome["report"] = _strata.export_print(**arguments)
                except Exception as error:  # noqa: BLE001 (reported below)
                    outcome["error"] = error

            worker = threading.Thread(target=work)
            worker.start()
            mesh = inner.data
            bpy.data.objects.remove(inner)  # while the native export runs on the worker
            bpy.data.meshes.remove(mesh)
            worker.join(120)
            self.assertFalse(worker.is_alive())
            self.assertNotIn("error", outcome)
            self.assertEqual(len(outcome["report"]["layers"]), 2)  # it exported what it gathered
            self.assertIn("report.json", os.listdir(self.out))

        return action

    def _cancelled(self, call):
        progress = _strata.Progress()
        progress.cancel()  # Esc before the first progress step: the call must stop and clean up
        return lambda: call(progress)

    def case_esc_export(self):
        return self._cancelled(lambda p: _strata.export_print([{"name": "Cube", "mesh": cube_mesh()}], [IDENTITY],
                                                               self.out, progress=p))

    def case_esc_validate(self):
        return self._cancelled(lambda p: _strata.validate_layers([cube_mesh()], progress=p))

    def case_esc_nesting(self):
        return self._cancelled(lambda p: _strata.nesting_order([cube_mesh(), cube_mesh()], progress=p))

    def case_esc_render(self):
        return self._cancelled(lambda p: _strata.render([{"mesh": cube_mesh()}], IDENTITY, IDENTITY, 64, 64,
                                                         progress=p))

    def case_esc_clip_export_operator(self):
        # the operator's own worker path: what its modal() runs after Esc sets progress.cancel
        from strata import export

        add_cube("Layer", layer_index=0)
        window_empty()
        progress = _strata.Progress()
        progress.cancel()
        return (lambda: export.run_export(bpy.context, self.out, progress=progress))


def _make_test(case_id, expected):
    def test(self):
        self.run_case(case_id, expected)

    test.__doc__ = f"{case_id}: expects {expected!r}"
    return test


for _case_id, _what, _expected in CASES:
    setattr(BadInputMatrix, f"test_{_case_id}", _make_test(_case_id, _expected))


class MatrixTable(unittest.TestCase):
    def test_every_row_has_a_case_and_a_unique_id(self):
        ids = [row[0] for row in CASES]
        self.assertEqual(len(ids), len(set(ids)))
        for case_id in ids:
            self.assertTrue(hasattr(BadInputMatrix, "case_" + case_id), case_id)

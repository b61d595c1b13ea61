"""Import Layered Artifact: the example manifest round-trips into objects, materials, maps, settings
and epochs; every bad manifest, escaping path, missing or corrupt file is refused with its message
and leaves the scene exactly as it was. Height Map to Normal Map gives the expected normals."""

import base64
import json
import math
import os
import shutil
import struct
import tempfile
import unittest
import zlib

import bpy

import helpers
from strata.pure import materials

HERE = os.path.dirname(os.path.abspath(__file__))
EXAMPLE = os.path.join(HERE, "..", "data", "manifest_example")
DATA = ("objects", "meshes", "materials", "images", "collections", "node_groups", "actions")


def reset_scene():
    """helpers.reset_scene() plus metres as scene units (other tests may change the unit scale)."""
    scene = helpers.reset_scene()
    scene.unit_settings.scale_length = 1.0
    return scene


def scene_state():
    """What a failed import must leave unchanged: every datablock by name, and the scene's objects."""
    state = {name: sorted(item.name for item in getattr(bpy.data, name)) for name in DATA}
    state["scene_objects"] = sorted(o.name for o in bpy.context.scene.objects)
    state["epoch"] = bpy.context.scene.strata.epoch
    return state


def write_png(path, width, height, pixel, channels=3):
    color_type = {1: 0, 3: 2, 4: 6}[channels]
    raw = b"".join(b"\0" + bytes(v for x in range(width) for v in pixel(x, y)) for y in range(height))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    with open(path, "wb") as handle:
        handle.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, color_type, 0, 0, 0))
                     + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def example_copy():
    folder = os.path.join(tempfile.mkdtemp(prefix="strata_import_"), "artifact")
    shutil.copytree(EXAMPLE, folder)
    with open(os.path.join(folder, "manifest.json"), encoding="utf-8") as handle:
        data = json.load(handle)
    return folder, data


def write_manifest(folder, data):
    path = os.path.join(folder, "manifest.json")
    with open(path, "w", encoding="utf-8") as handle:
        json.dump(data, handle)
    return path


class ImportExampleTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        reset_scene()
        cls.result = bpy.ops.strata.import_artifact(filepath=os.path.join(EXAMPLE, "manifest.json"))

    def test_import_finishes_with_one_collection_of_three_layers_outermost_first(self):
        self.assertEqual(self.result, {"FINISHED"})
        collection = bpy.data.collections["Example Vessel"]
        self.assertIn(collection, list(bpy.context.scene.collection.children))
        layers = sorted(collection.objects, key=lambda o: o.strata.layer_index)
        self.assertEqual([o.name for o in layers], ["Paint", "Coating", "Core"])
        self.assertEqual([o.strata.layer_index for o in layers], [0, 1, 2])
        self.assertTrue(all(o.strata.is_layer for o in layers))

    def test_layer_settings_come_from_the_manifest(self):
        paint, coating = bpy.data.objects["Paint"], bpy.data.objects["Coating"]
        self.assertEqual(tuple(round(c, 4) for c in paint.strata.tint), (0.9, 0.62, 0.28))
        self.assertTrue(paint.strata.highlight)
        self.assertFalse(coating.strata.highlight)
        self.assertAlmostEqual(coating.strata.tint_strength, 0.5)

    def test_meshes_are_in_scene_units_with_identity_transforms(self):
        # the example is in centimetres: the paint sphere has radius 1 cm = 0.01 m
        paint = bpy.data.objects["Paint"]
        self.assertEqual(paint.matrix_world, paint.matrix_world.Identity(4))
        base = paint.get("strata_epoch_base") or paint.data
        radius = max(v.co.length for v in base.vertices)
        self.assertAlmostEqual(radius, 0.01, places=6)
        self.assertEqual(len(bpy.data.objects["Core"].data.polygons), 120)

    def test_materials_wire_every_map_into_the_principled_bsdf(self):
        maps = materials.material_maps(bpy.data.objects["Paint"].material_slots[0].material)
        for key in ("base_color", "normal", "roughness", "metallic", "occlusion"):
            self.assertIsNotNone(maps[key], key)
        self.assertEqual(maps["normal"].name, "paint_normal.png")
        self.assertEqual(maps["roughness"].name, "paint_roughness.png")
        self.assertAlmostEqual(maps["normal_strength"], 0.8, places=5)
        self.assertEqual(maps["normal"].colorspace_settings.name, "Non-Color")
        self.assertEqual(maps["base_color"].colorspace_settings.name, "sRGB")

    def test_height_map_becomes_a_normal_map_for_the_coating(self):
        maps = materials.material_maps(bpy.data.objects["Coating"].material_slots[0].material)
        image = maps["normal"]
        self.assertIsNotNone(image)
        self.assertEqual(tuple(image.size), (8, 8))
        pixels = list(image.pixels)
        # the height is a sine along x: the normal's red channel varies along a row, green stays 0.5
        reds = [pixels[(3 * 8 + x) * 4] for x in range(8)]
        self.assertGreater(max(reds) - min(reds), 0.1)
        for x in range(8):
            self.assertAlmostEqual(pixels[(3 * 8 + x) * 4 + 1], 0.5, places=3)

    def test_epochs_become_shape_keys_and_variants(self):
        paint, coating = bpy.data.objects["Paint"], bpy.data.objects["Coating"]
        keys = [k.name for k in paint.data.shape_keys.key_blocks]
        self.assertEqual(keys, ["Basis", "Epoch 100", "Epoch 200"])
        drivers = paint.data.shape_keys.animation_data.drivers
        self.assertEqual(len(drivers), 2)
        self.assertIn("strata_epoch_mesh_1", coating)
        self.assertEqual(len(coating["strata_epoch_mesh_1"].vertices), 62)


class ImportRefusalTest(unittest.TestCase):
    def setUp(self):
        reset_scene()
        helpers.add_cube("Existing")
        self.folder, self.data = example_copy()
        self.before = scene_state()

    def tearDown(self):
        shutil.rmtree(os.path.dirname(self.folder), ignore_errors=True)

    def assert_refused_unchanged(self, *fragments):
        path = write_manifest(self.folder, self.data)
        with self.assertRaises(RuntimeError) as caught:
            bpy.ops.strata.import_artifact(filepath=path)
        for fragment in fragments:
            self.assertIn(fragment, str(caught.exception))
        self.assertEqual(scene_state(), self.before)

    def test_manifest_errors_are_refused_before_anything_is_created(self):
        self.data["layers"][2]["mesh"] = "../outside.stl"
        self.assert_refused_unchanged("layers[2].mesh:", "leaves the manifest's folder")

    def test_every_malformed_field_leaves_the_scene_unchanged(self):
        from test_manifest import MALFORMED_FIELDS

        with open(os.path.join(EXAMPLE, "manifest.json"), encoding="utf-8") as handle:
            original = handle.read()
        for change, fragment in MALFORMED_FIELDS:
            with self.subTest(fragment=fragment):
                self.data = json.loads(original)
                change(self.data)
                self.assert_refused_unchanged(fragment)

    def test_unknown_key_and_version_mismatch_are_refused(self):
        self.data["layers"][0]["colour"] = "red"
        self.assert_refused_unchanged("layers[0].colour: unknown key")
        self.data["layers"][0].pop("colour")
        self.data["strata_manifest"] = 3
        self.assert_refused_unchanged("strata_manifest: version 3 is not supported")

    def test_corrupt_mesh_files_in_the_last_layer_remove_everything_made_before(self):
        for extension, content in ((".obj", b"this is not an OBJ file\n"), (".ply", b"ply\nformat binary_little_endian 1.0\n"
                                   b"element vertex 99\nproperty float x\nend_header\n\x01\x02"),
                                   (".stl", b"solid broken\nfacet normal 0 0 1\n outer loop\n  vertex 0 0\n")):
            with self.subTest(extension=extension):
                name = f"broken{extension}"
                with open(os.path.join(self.folder, name), "wb") as handle:
                    handle.write(content)
                self.data["layers"][2]["mesh"] = name
                self.assert_refused_unchanged("layers[2].mesh:", name)

    def test_corrupt_image_is_refused_and_nothing_is_left(self):
        with open(os.path.join(self.folder, "textures", "broken.png"), "wb") as handle:
            handle.write(b"\x89PNG\r\n\x1a\nnot really")
        self.data["layers"][0]["textures"]["occlusion"] = "textures/broken.png"
        self.assert_refused_unchanged("layers[0].textures.occlusion:", "broken.png")

    def test_corrupt_height_map_for_normal_conversion_is_refused(self):
        with open(os.path.join(self.folder, "textures", "coating_height.png"), "wb") as handle:
            handle.write(b"garbage")
        self.assert_refused_unchanged("layers[1].textures.height:", "coating_height.png")

    def test_epoch_texture_of_another_size_is_refused(self):
        write_png(os.path.join(self.folder, "textures", "big.png"), 16, 16, lambda x, y: (1, 2, 3))
        self.data["layers"][0]["epochs"][2]["textures"]["base_color"] = "textures/big.png"
        self.assert_refused_unchanged("layers[0].epochs[2].textures.base_color:", "16 x 16", "8 x 8")

    def test_absolute_path_and_symbolic_link_leaving_the_folder_are_refused(self):
        outside = os.path.join(os.path.dirname(self.folder), "outside.png")
        shutil.copy(os.path.join(self.folder, "textures", "paint_color.png"), outside)
        self.data["layers"][0]["textures"]["base_color"] = outside
        self.assert_refused_unchanged("layers[0].textures.base_color:", "is an absolute path")
        if hasattr(os, "symlink"):
            os.symlink(outside, os.path.join(self.folder, "textures", "link.png"))
            self.data["layers"][0]["textures"]["base_color"] = "textures/link.png"
            self.assert_refused_unchanged("layers[0].textures.base_color:", "is a link that leads outside")

    def test_missing_file_is_refused(self):
        os.remove(os.path.join(self.folder, "coating_cracked.ply"))
        self.assert_refused_unchanged("layers[1].epochs[1].mesh: file 'coating_cracked.ply' does not exist")


class ImportedMaterialsTest(unittest.TestCase):
    def with_mtl(self):
        folder, data = example_copy()
        text = open(os.path.join(folder, "paint.obj"), encoding="ascii").read()
        with open(os.path.join(folder, "paint.obj"), "w", encoding="ascii") as handle:
            handle.write(text.replace("o Paint", "mtllib paint.mtl\no Paint\nusemtl Glaze"))
        with open(os.path.join(folder, "paint.mtl"), "w", encoding="ascii") as handle:
            handle.write("newmtl Glaze\nKd 0.8 0.1 0.1\nmap_Kd textures/paint_color.png\n")
        return folder, data

    def test_materials_the_manifest_replaces_leave_nothing_behind(self):
        reset_scene()
        folder, data = self.with_mtl()
        self.assertEqual(bpy.ops.strata.import_artifact(filepath=write_manifest(folder, data)), {"FINISHED"})
        self.assertNotIn("Glaze", bpy.data.materials)
        self.assertEqual([i.name for i in bpy.data.images if i.name.startswith("paint_color.png")], ["paint_color.png"])
        self.assertTrue(all(m.users > 0 for m in bpy.data.materials if m.name.startswith("Example Vessel")))

    def test_a_layer_without_textures_or_epochs_keeps_the_files_own_material(self):
        reset_scene()
        folder, data = self.with_mtl()
        data["layers"] = [{"name": "Paint", "mesh": "paint.obj"}]
        self.assertEqual(bpy.ops.strata.import_artifact(filepath=write_manifest(folder, data)), {"FINISHED"})
        self.assertEqual(bpy.data.objects["Paint"].material_slots[0].material.name, "Glaze")


class ImportUnitsTest(unittest.TestCase):
    def test_manifest_unit_is_converted_to_the_scenes_unit_scale(self):
        scene = reset_scene()
        scene.unit_settings.scale_length = 0.01  # one Blender unit is a centimetre
        try:
            self.assertEqual(bpy.ops.strata.import_artifact(filepath=os.path.join(EXAMPLE, "manifest.json")),
                             {"FINISHED"})
            core = bpy.data.objects["Core"].data
            self.assertAlmostEqual(max(v.co.length for v in core.vertices), 0.75, places=5)  # 0.75 cm
        finally:
            scene.unit_settings.scale_length = 1.0


class ImportAxesTest(unittest.TestCase):
    def test_y_up_files_are_turned_z_up(self):
        reset_scene()
        folder, data = example_copy()
        data["up_axis"] = "Y"
        data["unit"] = "m"
        data["layers"] = [{"name": "Core", "mesh": "core.stl"}]
        self.assertEqual(bpy.ops.strata.import_artifact(filepath=write_manifest(folder, data)), {"FINISHED"})
        core = bpy.data.objects["Core"].data
        # the file's pole at +Z (0, 0, 0.75) is its "forward" when Y is up: it ends up at -Y
        lowest_y = min(v.co.y for v in core.vertices)
        self.assertAlmostEqual(lowest_y, -0.75, places=5)
        self.assertAlmostEqual(max(v.co.z for v in core.vertices), max(-v.co.z for v in core.vertices), places=4)


def _gltf_box(path):
    """A minimal glTF 2.0 file (embedded buffer): a tetrahedron."""
    positions = [0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1]
    indices = [0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3]
    blob = struct.pack("<12f", *positions) + struct.pack("<12H", *indices)
    gltf = {
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}], "scene": 0, "nodes": [{"mesh": 0, "name": "Tet"}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [{"byteLength": len(blob), "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 24}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 1]},
                      {"bufferView": 1, "componentType": 5123, "count": 12, "type": "SCALAR"}],
    }
    with open(path, "w", encoding="utf-8") as handle:
        json.dump(gltf, handle)


class ImportGltfTest(unittest.TestCase):
    def test_gltf_layer_is_read_with_blenders_gltf_importer_or_refused_cleanly(self):
        reset_scene()
        folder, data = example_copy()
        _gltf_box(os.path.join(folder, "tet.gltf"))
        # the glTF importer of Debian's Blender 3.4 breaks on Debian's numpy (np.bool): probe it first
        try:
            bpy.ops.import_scene.gltf(filepath=os.path.join(folder, "tet.gltf"))
            works = True
        except (RuntimeError, AttributeError):
            works = False
        reset_scene()
        data["layers"] = [{"name": "Tet", "mesh": "tet.gltf"}]
        path = write_manifest(folder, data)
        if not works:
            before = scene_state()
            with self.assertRaises(RuntimeError) as caught:
                bpy.ops.strata.import_artifact(filepath=path)
            self.assertIn("layers[0].mesh: Blender could not read 'tet.gltf'", str(caught.exception))
            self.assertEqual(scene_state(), before)
            return
        self.assertEqual(bpy.ops.strata.import_artifact(filepath=path), {"FINISHED"})
        tet = bpy.data.objects["Tet"]
        self.assertEqual(len(tet.data.polygons), 4)
        self.assertTrue(tet.strata.is_layer)
        # glTF is Y-up: its +Y vertex (0, 1, 0) m -> 1 cm up along +Z in Blender
        self.assertAlmostEqual(max(v.co.z for v in tet.data.vertices), 0.01, places=6)


class HeightToNormalOperatorTest(unittest.TestCase):
    def test_ramp_height_map_gives_normals_tilted_against_the_slope(self):
        reset_scene()
        cube = helpers.add_cube("Surface")
        folder = tempfile.mkdtemp(prefix="strata_h2n_")
        path = os.path.join(folder, "ramp.png")
        # 16 x 16, height rising along x (U): 0 .. 255 over 15 pixels
        write_png(path, 16, 16, lambda x, y: (x * 17,), channels=1)
        result = bpy.ops.strata.height_to_normal(filepath=path, strength=1.0, size=(1.0, 1.0), height_scale=1.0)
        self.assertEqual(result, {"FINISHED"})
        image = bpy.data.images["ramp Normal"]
        pixels = list(image.pixels)
        # slope dh/du = 1 (the map is 1 unit wide, heights 0..1 over 15/16 of it): n ~ (-1, 0, 1) / sqrt(2)
        r, g, b = pixels[(8 * 16 + 8) * 4: (8 * 16 + 8) * 4 + 3]
        slope = (15 / 16) ** -1 * 1.0
        expected = -slope / math.sqrt(slope * slope + 1)
        self.assertAlmostEqual(2 * r - 1, expected, places=3)
        self.assertAlmostEqual(2 * g - 1, 0.0, places=3)
        self.assertGreater(b, 0.5)
        maps = materials.material_maps(cube.material_slots[0].material)
        self.assertEqual(maps["normal"], image)
        shutil.rmtree(folder, ignore_errors=True)

    def test_unreadable_height_map_is_an_error_naming_the_file(self):
        folder = tempfile.mkdtemp(prefix="strata_h2n_")
        path = os.path.join(folder, "bad.png")
        with open(path, "wb") as handle:
            handle.write(b"nope")
        with self.assertRaises(RuntimeError) as caught:
            bpy.ops.strata.height_to_normal(filepath=path)
        self.assertIn("bad.png", str(caught.exception))
        shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    unittest.main()

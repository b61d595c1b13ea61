"""The transparent print export from Blender: strata.export_print, its files, its errors.

Each test builds a small scene with Blender's own primitives, runs the operator as a script
would (bpy.ops.strata.export_print), and asserts on the files: what a slicer, an image reader
or Blender itself finds in them.
"""

import json
import math
import os
import re
import shutil
import subprocess
import unittest
from array import array

import bpy

from helpers import add_cube, reset_scene, temp_dir

CURA_DEFINITION = "/usr/share/cura/resources/definitions/fdmprinter.def.json"


def make_window(name="Window", location=(1.0, 0.0, 0.0), scale=(0.5, 1.2, 1.2), size=1.0, rotation=(0, 0, 0)):
    window = bpy.data.objects.new(name, None)
    window.empty_display_type = "CUBE"
    window.empty_display_size = size
    window.location = location
    window.scale = scale
    window.rotation_euler = rotation
    bpy.context.scene.collection.objects.link(window)
    window.strata.is_window = True
    return window


def painted_material(name, image):
    material = bpy.data.materials.new(name)
    material.use_nodes = True
    tree = material.node_tree
    bsdf = next(n for n in tree.nodes if n.type == "BSDF_PRINCIPLED")
    node = tree.nodes.new("ShaderNodeTexImage")
    node.image = image
    tree.links.new(node.outputs["Color"], bsdf.inputs["Base Color"])
    return material


def plain_image(name, size=64, rgba=(0.6, 0.4, 0.2, 1.0)):
    image = bpy.data.images.new(name, width=size, height=size, alpha=True)
    image.pixels.foreach_set(array("f", rgba) * (size * size))
    return image


def image_pixels(image):
    pixels = array("f", [0.0]) * (image.size[0] * image.size[1] * 4)
    image.pixels.foreach_get(pixels)
    return pixels


def two_layer_scene(scale_length=0.01):
    """A textured cube (layer 0, 2 units) around a plain cube (layer 1), a window over +X."""
    scene = reset_scene()
    scene.unit_settings.scale_length = scale_length  # 1 unit = 10 mm: a 20 mm print
    scene.strata.inset = 0.1
    outer = add_cube("Outer", size=2.0, layer_index=0)
    image = plain_image("Paint")
    outer.data.materials.append(painted_material("Paint", image))
    inner = add_cube("Inner", size=1.4, layer_index=1)
    plain = bpy.data.materials.new("Clay")
    plain.use_nodes = True
    inner.data.materials.append(plain)
    window = make_window()
    return scene, outer, inner, image, window


def export(directory):
    bpy.ops.strata.export_print(directory=directory)
    with open(os.path.join(directory, "report.json"), encoding="utf-8") as f:
        return json.load(f)


def triangle_uv_centre_inside_window(obj, window_box):
    """(u, v) at the centre of a loop triangle of `obj` whose corners all lie in the box."""
    mesh = obj.data
    mesh.calc_loop_triangles()
    uv = mesh.uv_layers.active.data
    lo, hi = window_box
    for tri in mesh.loop_triangles:
        points = [obj.matrix_world @ mesh.vertices[v].co for v in tri.vertices]
        if all(all(lo[a] <= p[a] <= hi[a] for a in range(3)) for p in points):
            us = [uv[l].uv for l in tri.loops]
            return sum(u[0] for u in us) / 3, sum(u[1] for u in us) / 3
    return None


class ExportTest(unittest.TestCase):
    def setUp(self):
        self.out = temp_dir("export")

    def tearDown(self):
        shutil.rmtree(self.out, ignore_errors=True)

    def test_export_writes_every_file_and_leaves_the_scene_and_images_untouched(self):
        scene, outer, _inner, image, _window = two_layer_scene()
        before = (len(bpy.data.objects), len(bpy.data.meshes), len(bpy.data.images), len(bpy.data.materials))
        pixels_before = image_pixels(image)
        report = export(self.out)
        self.assertEqual(sorted(os.listdir(self.out)),
                         ["artifact.3mf", "artifact.mtl", "artifact.obj", "layer0_Outer.png", "layer0_Outer.stl",
                          "layer1_Inner.png", "layer1_Inner.stl", "report.json"])
        self.assertTrue(report["watertight"])
        outer_report, inner_report = report["layers"]
        self.assertGreater(outer_report["inside_triangles"], 0)
        self.assertGreater(outer_report["texels_rewritten"], 0)
        self.assertTrue(inner_report["generated_texture"])
        self.assertEqual(outer_report["watertight_after"]["open_edges"], 0)
        # millimetres: the 2-unit cube at 10 mm per unit spans -10 .. 10
        self.assertAlmostEqual(outer_report["bbox_mm"]["max"][0], 10.0, places=3)
        self.assertEqual(before, (len(bpy.data.objects), len(bpy.data.meshes), len(bpy.data.images),
                                  len(bpy.data.materials)))
        self.assertEqual(image_pixels(image), pixels_before)
        self.assertEqual(outer.data.name, "Outer")

    def test_the_texel_painted_in_blender_under_the_window_is_the_one_made_transparent(self):
        scene, outer, _inner, image, _window = two_layer_scene()
        size = image.size[0]
        inside_uv = triangle_uv_centre_inside_window(outer, ((0.5, -1.2, -1.2), (1.5, 1.2, 1.2)))
        outside_uv = triangle_uv_centre_inside_window(outer, ((-1.5, -1.2, -1.2), (-0.9, 1.2, 1.2)))
        self.assertIsNotNone(inside_uv)
        self.assertIsNotNone(outside_uv)
        pixels = image_pixels(image)

        def paint(uv, rgba):
            x, y = int(uv[0] * size), int(uv[1] * size)
            pixels[(y * size + x) * 4:(y * size + x) * 4 + 4] = array("f", rgba)
            return x, y

        red = paint(inside_uv, (1.0, 0.0, 0.0, 1.0))
        green = paint(outside_uv, (0.0, 1.0, 0.0, 1.0))
        image.pixels.foreach_set(pixels)
        export(self.out)
        printed = bpy.data.images.load(os.path.join(self.out, "layer0_Outer.png"))
        try:
            out = image_pixels(printed)  # Blender's own reading: bottom row first
            width = printed.size[0]
            x, y = red
            self.assertEqual(tuple(round(v, 3) for v in out[(y * width + x) * 4:(y * width + x) * 4 + 4]),
                             (1.0, 1.0, 1.0, 0.0))
            x, y = green
            self.assertEqual(tuple(round(v, 3) for v in out[(y * width + x) * 4:(y * width + x) * 4 + 4]),
                             (0.0, 1.0, 0.0, 1.0))
        finally:
            bpy.data.images.remove(printed)

    def test_mirrored_uvs_use_the_transparent_tile_fallback(self):
        scene, outer, _inner, image, _window = two_layer_scene()
        # every face maps onto the whole image: the window's faces share texels with the others
        uv = outer.data.uv_layers.active.data
        corners = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
        for polygon in outer.data.polygons:
            for k, loop in enumerate(polygon.loop_indices):
                uv[loop].uv = corners[k % 4]
        report = export(self.out)
        layer = report["layers"][0]
        self.assertTrue(layer["tile_fallback"])
        self.assertGreater(layer["conflict_texels"], 0)
        self.assertEqual(layer["texels_rewritten"], 0)
        self.assertEqual(layer["texture_size"], [64, 64 + 8])
        self.assertTrue(any("transparent strip" in n for n in layer["notes"]))

    def test_cura_engine_slices_every_exported_stl_with_filament(self):
        if shutil.which("CuraEngine") is None or not os.path.isfile(CURA_DEFINITION):
            self.skipTest("CuraEngine or the cura printer definitions are not installed (scripts/setup.sh)")
        two_layer_scene()
        report = export(self.out)
        for layer in report["layers"]:
            gcode = os.path.join(self.out, layer["stl"] + ".gcode")
            with open(os.path.join(self.out, "cura.log"), "w") as log:
                subprocess.run(["CuraEngine", "slice", "-j", CURA_DEFINITION, "-s", "center_object=true",
                                "-o", gcode, "-e0", "-l", os.path.join(self.out, layer["stl"])],
                               stdout=log, stderr=subprocess.STDOUT, check=True, timeout=300)
            self.assertGreater(filament_mm3(gcode), 100.0, layer["name"])

    def test_blender_reimports_the_obj_with_its_textures(self):
        scene, *_ = two_layer_scene()
        export(self.out)
        result = bpy.ops.strata.preview_print(directory=self.out)
        self.assertEqual(result, {"FINISHED"})
        collection = next(c for c in bpy.data.collections if c.name.startswith("Print Preview"))
        self.assertEqual(len(collection.objects), 2)
        for obj in collection.objects:
            images = [n.image for slot in obj.material_slots if slot.material and slot.material.use_nodes
                      for n in slot.material.node_tree.nodes if n.type == "TEX_IMAGE" and n.image]
            self.assertTrue(images, obj.name)
            self.assertGreater(images[0].size[0], 0)
        # the preview sits where the layers are: the 2-unit cube spans -1 .. 1
        outer = max(collection.objects, key=lambda o: o.dimensions.x)
        self.assertAlmostEqual(outer.dimensions.x, 2.0, places=3)

    def test_preview_print_loads_the_last_export_wherever_it_went(self):
        scene, *_ = two_layer_scene()
        # the scene's own Export Folder has nothing; the export went elsewhere (File > Export's browser)
        empty = temp_dir("export_folder")
        self.addCleanup(shutil.rmtree, empty, True)
        self.addCleanup(setattr, scene.strata, "export_dir", scene.strata.export_dir)
        scene.strata.export_dir = empty
        scene.strata.last_export_dir = ""
        with self.assertRaises(RuntimeError) as caught:  # nothing exported yet: it says where it looked
            bpy.ops.strata.preview_print()
        self.assertIn(f"No exported OBJ at {os.path.join(os.path.normpath(empty), 'artifact.obj')}",
                      str(caught.exception))
        self.assertFalse(any(c.name.startswith("Print Preview") for c in bpy.data.collections))
        export(self.out)
        self.assertEqual(scene.strata.last_export_dir, os.path.normpath(self.out))
        result = bpy.ops.strata.preview_print()
        self.assertEqual(result, {"FINISHED"})
        collection = next(c for c in bpy.data.collections if c.name.startswith("Print Preview"))
        self.assertEqual(len(collection.objects), 2)
        self.assertEqual(os.listdir(empty), [])

    def test_inner_layer_window_shrinks_by_the_inset_and_can_vanish(self):
        scene, *_ = two_layer_scene()
        scene.strata.inset = 0.6  # the window's x half-extent is 0.5: layer 1 loses it
        report = export(self.out)
        self.assertEqual(report["layers"][0]["skipped_windows"], [])
        self.assertEqual(report["layers"][1]["skipped_windows"], ["Window"])
        self.assertEqual(report["layers"][1]["inside_triangles"], 0)

    def saved_source(self, file_format, depth, name):
        """An image file written by Blender's own writer (format, bits) and loaded back."""
        folder = temp_dir("sources")
        self.addCleanup(shutil.rmtree, folder, True)
        scene = bpy.context.scene
        settings = scene.render.image_settings
        settings.file_format = file_format
        if file_format == "PNG":
            settings.color_mode = "RGBA"
            settings.color_depth = depth
        path = os.path.join(folder, name)
        plain_image("Source", size=16, rgba=(0.7, 0.5, 0.3, 1.0)).save_render(path, scene=scene)
        image = bpy.data.images.load(path, check_existing=False)
        bpy.data.materials["Paint"].node_tree.nodes["Image Texture"].image = image
        return image

    def png_header(self, path):
        with open(path, "rb") as f:
            data = f.read(33)
        self.assertEqual(data[:8], b"\x89PNG\r\n\x1a\n")
        return data[24], data[25]  # bit depth, colour type (6 = RGBA)

    def test_a_jpeg_source_becomes_an_rgba_png(self):
        two_layer_scene()
        self.saved_source("JPEG", "8", "paint.jpg")
        report = export(self.out)
        self.assertEqual(self.png_header(os.path.join(self.out, "layer0_Outer.png")), (8, 6))
        self.assertTrue(any("JPEG" in n for n in report["layers"][0]["notes"]), report["layers"][0]["notes"])

    def test_a_16_bit_source_is_written_at_8_bits_with_a_note(self):
        two_layer_scene()
        image = self.saved_source("PNG", "16", "paint16.png")
        self.assertTrue(image.is_float)  # Blender holds 16-bit PNGs as float buffers
        report = export(self.out)
        self.assertEqual(self.png_header(os.path.join(self.out, "layer0_Outer.png")), (8, 6))
        notes = report["layers"][0]["notes"]
        self.assertTrue(any("16 bits per channel; written at 8 bits" in n for n in notes), notes)

    # --- bad input: a clear message, nothing written

    def assert_fails_cleanly(self, words):
        with self.assertRaises(RuntimeError) as caught:
            bpy.ops.strata.export_print(directory=self.out)
        self.assertIn(words, str(caught.exception))
        self.assertEqual(os.listdir(self.out), [])

    def use_image_file(self, write):
        """Point the paint material at an image file made by `write(path)` (then reloaded)."""
        folder = temp_dir("images")
        self.addCleanup(shutil.rmtree, folder, True)
        path = os.path.join(folder, "paint.png")
        source = plain_image("Source", size=8)
        source.filepath_raw = path
        source.file_format = "PNG"
        source.save()
        image = bpy.data.images.load(path, check_existing=False)
        bpy.data.materials["Paint"].node_tree.nodes["Image Texture"].image = image
        write(path)
        image.reload()
        return image

    def test_a_missing_image_file_is_reported_by_name(self):
        two_layer_scene()
        self.use_image_file(os.remove)
        self.assert_fails_cleanly("has no pixels")

    def test_a_corrupt_image_file_is_reported_by_name(self):
        two_layer_scene()

        def corrupt(path):
            with open(path, "wb") as f:
                f.write(b"\x89PNG\r\n\x1a\n not really a png")

        self.use_image_file(corrupt)
        self.assert_fails_cleanly("has no pixels")

    def test_an_unsupported_colour_space_is_refused(self):
        _scene, _outer, _inner, image, _window = two_layer_scene()
        names = [item.identifier for item in
                 image.colorspace_settings.bl_rna.properties["name"].enum_items]
        odd = next((n for n in ("Filmic Log", "AgX Log", "XYZ") if n in names), None)
        if odd is None:
            self.skipTest("no unusual colour space in this Blender")
        image.colorspace_settings.name = odd
        self.assert_fails_cleanly("unsupported colour space")

    def test_a_mesh_without_uvs_but_with_an_image_is_refused(self):
        _scene, outer, _inner, _image, _window = two_layer_scene()
        outer.data.uv_layers.remove(outer.data.uv_layers[0])
        outer.data.update()  # tag it, as an edit in the UI does, so the depsgraph sees it
        self.assert_fails_cleanly("no UV map")

    def test_an_open_layer_is_refused(self):
        _scene, _outer, inner, _image, _window = two_layer_scene()
        import bmesh

        bm = bmesh.new()
        bm.from_mesh(inner.data)
        bm.faces.ensure_lookup_table()
        bmesh.ops.delete(bm, geom=[bm.faces[0]], context="FACES_ONLY")
        bm.to_mesh(inner.data)
        bm.free()
        self.assert_fails_cleanly("is not closed")

    def test_nan_coordinates_are_refused(self):
        _scene, outer, _inner, _image, _window = two_layer_scene()
        outer.data.vertices[0].co = (math.nan, 0.0, 0.0)
        self.assert_fails_cleanly("non-finite coordinate")

    def test_a_folder_that_cannot_be_written_is_refused(self):
        two_layer_scene()
        with self.assertRaises(RuntimeError) as caught:
            bpy.ops.strata.export_print(directory="/proc/self/strata-print")
        self.assertIn("export folder", str(caught.exception))


def filament_mm3(gcode_path):
    """Filament volume (mm^3) extruded by a G-code file (absolute E, G92 resets), 2.85 mm filament."""
    length = 0.0
    e = 0.0
    number = re.compile(r"E(-?[0-9.]+)")
    with open(gcode_path, encoding="utf-8", errors="replace") as f:
        for line in f:
            if line.startswith("G92"):
                m = number.search(line)
                if m:
                    e = float(m.group(1))
            elif line.startswith(("G1", "G0")):
                m = number.search(line)
                if m:
                    value = float(m.group(1))
                    if value > e:
                        length += value - e
                    e = value
    return length * math.pi * (2.85 / 2) ** 2


if __name__ == "__main__":
    unittest.main()

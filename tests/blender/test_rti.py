"""strata.import_rti and the relight preview: an RTI written by the native writer is attached to a
layer by UVs and by projection from a camera; the baked normal map and albedo land in the layer's
material; relighting gives the expected pixels; bad input raises."""

import math
import os
import unittest
from array import array

import bpy

from helpers import reset_scene, select_only, temp_dir

from strata import _strata

SIZE = 16
TILT = (0.3, -0.2)  # the left half's normal tilt (x, y); the right half is flat


def pixel_normal(x, _y):
    if x < SIZE // 2:
        nx, ny = TILT
        return (nx, ny, math.sqrt(1 - nx * nx - ny * ny))
    return (0.0, 0.0, 1.0)


def albedo(x, y):
    return (0.2 + 0.6 * x / SIZE, 0.3 + 0.4 * y / SIZE, 0.5)


def exact_ptm():
    """An LRGB PTM whose biquadratic peaks at each pixel's normal: 1 - k |(u, v) - n_xy|^2."""
    k = 0.5
    coefficients, rgb = array("f"), array("f")
    for y in range(SIZE):
        for x in range(SIZE):
            nu, nv, _ = pixel_normal(x, y)
            coefficients.extend([-k, -k, 0.0, 2 * k * nu, 2 * k * nv, 1.0 - k * (nu * nu + nv * nv)])
            rgb.extend(albedo(x, y))
    return {"width": SIZE, "height": SIZE, "basis": "PTM", "color": "LRGB", "terms": 6, "format": "",
            "coefficients": coefficients, "rgb": rgb}


def decode(image, x, y):
    i = (y * image.size[0] + x) * 4
    p = image.pixels[i:i + 4]
    return tuple(2.0 * c - 1.0 for c in p[:3])


def linked_from(socket):
    return socket.links[0].from_node if socket.is_linked else None


class ImportRtiTest(unittest.TestCase):
    def setUp(self):
        reset_scene()
        self.folder = temp_dir("rti")
        self.path = os.path.join(self.folder, "tablet.ptm")
        _strata.rti_write(self.path, exact_ptm())
        bpy.ops.mesh.primitive_plane_add(size=2.0)  # UVs cover 0..1: u along +x, v along +y
        self.layer = bpy.context.active_object
        self.layer.name = "Tablet"
        self.layer.strata.is_layer = True
        select_only([self.layer])

    def assert_normals_baked(self, image):
        for x, y in ((2, 3), (12, 9)):
            got = decode(image, x, y)
            expected = pixel_normal(x, y)
            angle = math.degrees(math.acos(max(-1.0, min(1.0, sum(a * b for a, b in zip(got, expected))))))
            self.assertLess(angle, 2.0, f"texel {x},{y}: {got} vs {expected}")

    def test_import_by_uvs_bakes_normal_and_albedo_into_the_layer_material(self):
        result = bpy.ops.strata.import_rti(filepath=self.path, size=SIZE)
        self.assertEqual(result, {"FINISHED"})
        normal = bpy.data.images["Tablet RTI Normal"]
        albedo_image = bpy.data.images["Tablet RTI Albedo"]
        self.assertEqual(tuple(normal.size), (SIZE, SIZE))
        self.assertEqual(normal.colorspace_settings.name, "Non-Color")
        self.assert_normals_baked(normal)
        i = (5 * SIZE + 7) * 4
        for c in range(3):
            self.assertAlmostEqual(albedo_image.pixels[i + c], albedo(7, 5)[c], delta=2.0 / 255)
        material = self.layer.material_slots[0].material
        principled = next(n for n in material.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
        self.assertEqual(linked_from(principled.inputs["Base Color"]).image, albedo_image)
        normal_map = linked_from(principled.inputs["Normal"])
        self.assertEqual(normal_map.type, "NORMAL_MAP")
        self.assertEqual(linked_from(normal_map.inputs["Color"]).image, normal)
        settings = self.layer.strata_rti
        self.assertEqual(settings.path, self.path)
        self.assertIn("PTM_FORMAT_LRGB", settings.format)

    def test_import_again_replaces_the_maps_instead_of_stacking_nodes(self):
        bpy.ops.strata.import_rti(filepath=self.path, size=SIZE)
        bpy.ops.strata.import_rti(filepath=self.path, size=SIZE)
        material = self.layer.material_slots[0].material
        self.assertEqual(sum(1 for n in material.node_tree.nodes if n.type == "NORMAL_MAP"), 1)
        self.assertEqual(sum(1 for i in bpy.data.images if i.name.startswith("Tablet RTI Normal")), 1)

    def test_projection_from_a_camera_above_matches_the_uv_bake(self):
        camera_data = bpy.data.cameras.new("RTI Camera")
        camera_data.type = "ORTHO"
        camera_data.ortho_scale = 2.0
        camera = bpy.data.objects.new("RTI Camera", camera_data)
        bpy.context.scene.collection.objects.link(camera)
        camera.location = (0.0, 0.0, 5.0)  # looking down -z at the plane
        select_only([self.layer])
        result = bpy.ops.strata.import_rti(filepath=self.path, size=SIZE, mapping="PROJECTION", camera=camera.name)
        self.assertEqual(result, {"FINISHED"})
        self.assert_normals_baked(bpy.data.images["Tablet RTI Normal"])
        self.assertEqual(self.layer.strata_rti.camera, camera)

    def test_relight_preview_shows_false_colour_normals_and_the_lit_colour(self):
        bpy.ops.strata.import_rti(filepath=self.path, size=SIZE)
        settings = self.layer.strata_rti
        settings.mode = "NORMALS"
        self.assertEqual(bpy.ops.strata.rti_relight_preview(), {"FINISHED"})
        relit = bpy.data.images["Tablet RTI Relit"]
        got = decode(relit, 1, 1)
        for a, b in zip(got, pixel_normal(1, 1)):
            self.assertAlmostEqual(a, b, delta=0.02)
        # the default mode with the light straight above: the flat half shows its albedo
        settings.mode = "STANDARD"
        settings.elevation = math.pi / 2
        bpy.ops.strata.rti_relight_preview()
        relit = bpy.data.images["Tablet RTI Relit"]
        i = (4 * SIZE + 12) * 4
        for c in range(3):
            self.assertAlmostEqual(relit.pixels[i + c], albedo(12, 4)[c], delta=2.0 / 255)

    def test_bad_files_and_layers_without_uvs_raise(self):
        broken = os.path.join(self.folder, "broken.ptm")
        with open(broken, "wb") as handle:
            handle.write(b"PTM_1.2\nPTM_FORMAT_JPEG_LRGB\n4\n4\n1 1 1 1 1 1\n0 0 0 0 0 0\n")
        with self.assertRaises(RuntimeError) as caught:
            bpy.ops.strata.import_rti(filepath=broken)
        self.assertIn("unsupported variant", str(caught.exception))
        bpy.ops.mesh.primitive_cube_add()
        cube = bpy.context.active_object
        cube.data.uv_layers.remove(cube.data.uv_layers[0])
        with self.assertRaises(RuntimeError) as caught:
            bpy.ops.strata.import_rti(filepath=self.path)
        self.assertIn("no UV map", str(caught.exception))


if __name__ == "__main__":
    unittest.main()

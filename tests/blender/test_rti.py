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


def image_floats(image):
    pixels = array("f", [0.0]) * (image.size[0] * image.size[1] * 4)
    image.pixels.foreach_get(pixels)
    return pixels


class RelightRtiLayerTest(unittest.TestCase):
    """The RTI's coefficients in the layer's UV space: packed with the file, relit by the native
    renderer for the panel's light (angles or a light object) and mode."""

    def setUp(self):
        reset_scene()
        self.folder = temp_dir("rti_relight")
        self.path = os.path.join(self.folder, "tablet.ptm")
        _strata.rti_write(self.path, exact_ptm())
        bpy.ops.mesh.primitive_plane_add(size=2.0)
        self.layer = bpy.context.active_object
        self.layer.name = "Tablet"
        self.layer.strata.is_layer = True
        self.layer.strata.tint_strength = 0.0
        select_only([self.layer])
        self.assertEqual(bpy.ops.strata.import_rti(filepath=self.path, size=SIZE), {"FINISHED"})
        scene = bpy.context.scene
        data = bpy.data.cameras.new("Top")
        data.type = "ORTHO"
        data.ortho_scale = 2.0
        camera = bpy.data.objects.new("Top", data)
        camera.location = (0.0, 0.0, 5.0)  # one render pixel per texel, looking down at the plane
        scene.collection.objects.link(camera)
        scene.camera = camera
        scene.strata.view_mode, scene.strata.shading = "LAYERS", "PBR"

    def render(self):
        self.assertEqual(bpy.ops.strata.render_layer_view(width=SIZE, height=SIZE), {"FINISHED"})
        return image_floats(bpy.data.images["Strata Layer View"])

    def relit(self):
        self.assertEqual(bpy.ops.strata.rti_relight_preview(), {"FINISHED"})
        return image_floats(bpy.data.images["Tablet RTI Relit"])

    def test_import_packs_coefficient_maps_that_survive_saving_and_reloading(self):
        settings = self.layer.strata_rti
        self.assertEqual((settings.basis, settings.color, settings.terms), ("PTM", "LRGB", 6))
        self.assertEqual(len(settings.coefficients), 4)  # 6 terms + colour + normal, 3 per image
        images = [p.image for p in settings.coefficients]
        self.assertEqual([i.name for i in images], [f"Tablet RTI Coefficients {k}" for k in range(4)])
        for image in images:
            self.assertEqual(image.colorspace_settings.name, "Non-Color")
            self.assertTrue(image.is_float)
            self.assertIsNotNone(image.packed_file)
        before = [image_floats(i) for i in images]
        path = os.path.join(self.folder, "relit.blend")
        bpy.ops.wm.save_as_mainfile(filepath=path)
        bpy.ops.wm.open_mainfile(filepath=path)
        layer = bpy.data.objects["Tablet"]
        after = [image_floats(p.image) for p in layer.strata_rti.coefficients]
        self.assertEqual(len(after), 4)
        for plane, (a, b) in enumerate(zip(before, after)):
            worst = max(abs(x - y) for x, y in zip(a, b))
            self.assertLess(worst, 2e-3, f"plane {plane} changed by {worst} on save and reload")

    def test_render_shows_the_rti_relit_as_the_relight_preview_shows_it(self):
        settings = self.layer.strata_rti
        for mode in ("STANDARD", "SPECULAR", "DIFFUSE_GAIN", "NORMALS"):
            settings.mode = mode
            settings.azimuth, settings.elevation = math.radians(30.0), math.radians(50.0)
            rendered, expected = self.render(), self.relit()
            worst = max(abs(rendered[i] - expected[i]) for i in range(len(expected)) if i % 4 != 3)
            self.assertLess(worst, 2.0 / 255, f"mode {mode}")

    def test_a_light_object_relights_the_render_slopes_facing_it_get_brighter(self):
        settings = self.layer.strata_rti
        sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
        bpy.context.scene.collection.objects.link(sun)
        settings.light = sun

        def tilted_minus_flat(pixels):  # the left half tilts towards +x (TILT), the right is flat
            y = SIZE // 2
            return pixels[(y * SIZE + 3) * 4] - pixels[(y * SIZE + 12) * 4]

        sun.rotation_euler = (0.0, math.radians(60.0), 0.0)  # shines from +x (its +Z leans to +x)
        from_right = self.render()
        sun.rotation_euler = (0.0, math.radians(-60.0), 0.0)  # from -x
        from_left = self.render()
        self.assertNotEqual(list(from_right), list(from_left))
        self.assertGreater(tilted_minus_flat(from_right), tilted_minus_flat(from_left) + 0.05)

    def test_geometry_shading_ignores_the_rti(self):
        settings = self.layer.strata_rti
        bpy.context.scene.strata.shading = "GEOMETRY"
        settings.azimuth = 0.0
        first = self.render()
        settings.azimuth = math.pi
        self.assertEqual(list(first), list(self.render()))


class DragLightMappingTest(unittest.TestCase):
    """The hemisphere widget's mapping (strata.pure.rti_light, no bpy): the disc seen from above."""

    def setUp(self):
        import sys

        self.light = sys.modules["strata.pure.rti_light"]

    def test_centre_is_straight_above_and_the_rim_is_the_horizon(self):
        azimuth, elevation = self.light.widget_to_angles(0.0, 0.0)
        self.assertAlmostEqual(elevation, math.pi / 2)
        azimuth, elevation = self.light.widget_to_angles(1.0, 0.0)
        self.assertAlmostEqual((azimuth, elevation), (0.0, 0.0))
        azimuth, elevation = self.light.widget_to_angles(0.0, 3.0)  # past the rim: stays on it
        self.assertAlmostEqual((azimuth, elevation), (math.pi / 2, 0.0))

    def test_a_point_of_the_disc_is_the_light_seen_from_above(self):
        for x, y in ((0.3, -0.4), (-0.7, 0.1), (0.05, 0.9)):
            light = self.light.light_from_angles(*self.light.widget_to_angles(x, y))
            self.assertAlmostEqual(light[0], x, places=6)
            self.assertAlmostEqual(light[1], y, places=6)
            self.assertAlmostEqual(light[2], math.sqrt(1 - x * x - y * y), places=6)
            self.assertEqual(tuple(round(v, 6) for v in self.light.angles_to_widget(
                *self.light.widget_to_angles(x, y))), (round(x, 6), round(y, 6)))

    def test_angles_of_a_light_round_trip(self):
        azimuth, elevation = self.light.angles_from_light(self.light.light_from_angles(2.0, 0.4))
        self.assertAlmostEqual(azimuth, 2.0)
        self.assertAlmostEqual(elevation, 0.4)
        self.assertIn("Elevation 23", self.light.readout(2.0, 0.4))


if __name__ == "__main__":
    unittest.main()

"""Measure Thickness / Measure Change in Blender: the attributes on nested UV spheres and a dented
shape key, the JSON report (mm, the export's unit scale) and histograms beside it, the bad-input
refusals that leave the scene untouched, and the MEASURE shading of Render Layer View (colours
through the outer layer, the legend)."""

import json
import math
import os
import struct
import unittest
from array import array

import bpy

import helpers
from strata import measure_ops
from strata.pure import measure


def reset_scene(scale_length=1.0):
    scene = helpers.reset_scene()
    scene.unit_settings.scale_length = scale_length
    scene.strata.shading = "PBR"
    scene.strata.measure_range_auto = True
    if measure_ops.STATS_KEY in scene:
        del scene[measure_ops.STATS_KEY]
    return scene


def add_sphere(name, radius, layer_index=None, segments=64, rings=32):
    bpy.ops.mesh.primitive_uv_sphere_add(radius=radius, segments=segments, ring_count=rings)
    obj = bpy.context.active_object
    obj.name = obj.data.name = name
    if layer_index is not None:
        obj.strata.is_layer = True
        obj.strata.layer_index = layer_index
    return obj


def values(obj, name):
    attribute = obj.data.attributes[name]
    out = array("f", [0.0]) * len(obj.data.vertices)
    attribute.data.foreach_get("value", out)
    return out


def nested_spheres():
    return add_sphere("Paint", 1.0, 0), add_sphere("Coating", 0.8, 1), add_sphere("Core", 0.5, 2)


class MeasureThicknessTest(unittest.TestCase):
    def setUp(self):
        self.scene = reset_scene()

    def test_nested_spheres_are_r_minus_r_thick_by_both_measures(self):
        paint, coating, core = nested_spheres()
        self.assertEqual(bpy.ops.strata.measure_thickness(), {"FINISHED"})
        for obj, expected in ((paint, 0.2), (coating, 0.3)):
            for name in ("strata_thickness", "strata_thickness_normal"):
                got = values(obj, name)
                self.assertEqual(obj.data.attributes[name].domain, "POINT")
                self.assertLess(max(abs(v - expected) for v in got), 0.005 * expected, (obj.name, name))
        self.assertNotIn("strata_thickness", core.data.attributes, "the innermost layer has no inner neighbour")

    def test_innermost_layer_is_skipped_with_a_message(self):
        nested_spheres()
        pairs, messages, _ = measure_ops.measure_thickness(bpy.context)
        self.assertEqual([(p["layer"], p["reference"]) for p in pairs], [("Paint", "Coating"), ("Coating", "Core")])
        self.assertTrue(any("'Core'" in m and "skipped" in m for m in messages), messages)

    def test_a_single_layer_is_refused_with_the_skip_message(self):
        add_sphere("Core", 0.5, 0)
        with self.assertRaisesRegex(RuntimeError, "'Core' has no inner layer"):
            bpy.ops.strata.measure_thickness()

    def test_report_is_in_millimetres_with_a_histogram_per_pair(self):
        self.scene.unit_settings.scale_length = 0.01  # 1 unit = 10 mm
        nested_spheres()
        folder = helpers.temp_dir("measure")
        path = os.path.join(folder, "thickness.json")
        self.assertEqual(bpy.ops.strata.measure_thickness(filepath=path), {"FINISHED"})
        with open(path) as handle:
            report = json.load(handle)
        self.assertEqual(report["unit"], "mm")
        paint = report["pairs"][0]
        self.assertEqual((paint["layer"], paint["reference"]), ("Paint", "Coating"))
        for key in ("strata_thickness", "strata_thickness_normal"):
            stats = paint[key]
            self.assertEqual(stats["vertex_count"], 64 * 31 + 2)
            self.assertEqual(stats["no_hit"], 0)
            for name in ("min", "p5", "median", "p95", "max", "mean"):
                self.assertAlmostEqual(stats[name], 2.0, delta=0.01, msg=(key, name))
        self.assertAlmostEqual(report["pairs"][1]["strata_thickness"]["median"], 3.0, delta=0.015)
        for index, pair in enumerate(report["pairs"]):
            png = measure.histogram_path(path, index, pair)
            with open(png, "rb") as handle:
                head = handle.read(24)
            self.assertEqual(head[:8], b"\x89PNG\r\n\x1a\n")
            self.assertEqual(struct.unpack(">II", head[16:24]), (640, 360))

    def test_open_inner_layer_gets_closest_distances_and_counts_escaping_rays(self):
        paint = add_sphere("Paint", 1.0, 0)
        coating = add_sphere("Coating", 0.8, 1)
        mesh = coating.data  # keep only a cap over +Z: an open surface
        import bmesh

        edit = bmesh.new()
        edit.from_mesh(mesh)
        bmesh.ops.delete(edit, geom=[f for f in edit.faces if f.calc_center_median().z < 0.55], context="FACES")
        edit.to_mesh(mesh)
        edit.free()
        self.assertEqual(bpy.ops.strata.measure_thickness(), {"FINISHED"})
        closest, normal = values(paint, "strata_thickness"), values(paint, "strata_thickness_normal")
        self.assertFalse(any(math.isnan(v) for v in closest))
        misses = sum(math.isnan(v) for v in normal)
        self.assertGreater(misses, len(normal) // 3)
        stats = measure_ops.stored_stats(self.scene)["THICKNESS"]["pairs"][0]["stats"]
        self.assertEqual(stats["strata_thickness_normal"]["no_hit"], misses)
        self.assertEqual(stats["strata_thickness"]["no_hit"], 0)

    def test_attribute_of_another_type_is_replaced(self):
        paint, _coating, _core = nested_spheres()
        paint.data.attributes.new("strata_thickness", "INT", "FACE")
        pairs, messages, _ = measure_ops.measure_thickness(bpy.context)
        attribute = paint.data.attributes["strata_thickness"]
        self.assertEqual((attribute.data_type, attribute.domain), ("FLOAT", "POINT"))
        self.assertTrue(any("replaced" in m and "strata_thickness" in m for m in messages), messages)

    def test_nan_positions_are_refused_naming_the_layer_and_nothing_is_written(self):
        paint, coating, _core = nested_spheres()
        positions = array("f", [0.0]) * (3 * len(coating.data.vertices))
        coating.data.vertices.foreach_get("co", positions)
        positions[7] = math.nan
        coating.data.vertices.foreach_set("co", positions)
        coating.data.update()
        with self.assertRaisesRegex(RuntimeError, "'Coating'.*non-finite"):
            bpy.ops.strata.measure_thickness()
        self.assertNotIn("strata_thickness", paint.data.attributes)
        self.assertNotIn(measure_ops.STATS_KEY, self.scene)


class MeasureChangeTest(unittest.TestCase):
    def setUp(self):
        self.scene = reset_scene()

    def dented(self, depth):
        """A sphere whose shape key pushes the vertices near +Z inward onto a spherical cap."""
        survey = add_sphere("Survey 2", 1.0)
        survey.shape_key_add(name="Basis")
        key = survey.shape_key_add(name="Dent")
        rho = 0.5
        cz = 1.0 + rho - depth
        for point in key.data:
            co = point.co
            if co.x ** 2 + co.y ** 2 + (co.z - cz) ** 2 < rho ** 2:
                uz = co.z / co.length
                t = uz * cz - math.sqrt(uz * uz * cz * cz - cz * cz + rho * rho)
                point.co = co.normalized() * t
        key.value = 1.0
        return survey

    def test_dent_is_minus_d_at_its_centre_and_zero_far_away_on_the_evaluated_shape_key(self):
        reference = add_sphere("Survey 1", 1.0)
        survey = self.dented(0.1)
        helpers.select_only([survey, reference])
        self.assertEqual(bpy.ops.strata.measure_change(), {"FINISHED"})
        change = values(survey, "strata_change")
        top = max(range(len(survey.data.vertices)), key=lambda i: survey.data.vertices[i].co.z)
        self.assertAlmostEqual(change[top], -0.1, delta=0.0005)
        far = [change[i] for i, v in enumerate(survey.data.vertices) if v.co.z < 0.5]
        self.assertLess(max(abs(v) for v in far), 1e-6)

    def test_coincident_meshes_are_zero_apart(self):
        reference = add_sphere("Survey 1", 1.0)
        survey = add_sphere("Survey 2", 1.0)
        helpers.select_only([survey, reference])
        self.assertEqual(bpy.ops.strata.measure_change(), {"FINISHED"})
        self.assertLess(max(abs(v) for v in values(survey, "strata_change")), 1e-6)

    def test_reference_that_is_not_a_mesh_is_refused_by_name(self):
        survey = add_sphere("Survey 2", 1.0)
        bpy.ops.object.empty_add()
        empty = bpy.context.active_object
        empty.name = "Marker"
        helpers.select_only([survey, empty])
        with self.assertRaisesRegex(RuntimeError, "'Marker' is not a mesh"):
            bpy.ops.strata.measure_change()
        self.assertNotIn("strata_change", survey.data.attributes)

    def test_empty_reference_is_refused_by_name(self):
        survey = add_sphere("Survey 2", 1.0)
        mesh = bpy.data.meshes.new("Nothing")
        empty = bpy.data.objects.new("Nothing", mesh)
        self.scene.collection.objects.link(empty)
        helpers.select_only([survey, empty])
        with self.assertRaisesRegex(RuntimeError, "'Nothing' is empty"):
            bpy.ops.strata.measure_change()
        self.assertNotIn("strata_change", survey.data.attributes)


class MeasureShadingTest(unittest.TestCase):
    def setUp(self):
        self.scene = reset_scene()
        self.paint, self.coating, self.core = nested_spheres()
        bpy.ops.object.camera_add(location=(0.0, -5.0, 0.0), rotation=(math.pi / 2, 0.0, 0.0))
        self.scene.camera = bpy.context.active_object
        self.scene.render.resolution_x = self.scene.render.resolution_y = 160
        self.scene.render.resolution_percentage = 100
        bpy.ops.strata.measure_thickness()
        self.scene.strata.shading = "MEASURE"
        self.scene.strata.v_alpha = 1.0

    def render(self):
        self.assertEqual(bpy.ops.strata.render_layer_view(), {"FINISHED"})
        image = bpy.data.images["Strata Layer View"]
        pixels = array("f", [0.0]) * (4 * image.size[0] * image.size[1])
        image.pixels.foreach_get(pixels)
        return pixels, image.size[0]

    def centre(self, pixels, width):
        i = 4 * (width // 2 * width + width // 2)
        return tuple(round(v * 255) for v in pixels[i : i + 3])

    def test_each_layer_shows_its_thickness_through_the_colour_map_and_through_the_paint(self):
        self.scene.strata.measure_legend = False
        # the auto range is 0.2 .. 0.3: the paint (0.2 thick) is the map's first colour, the
        # coating (0.3) its last, seen through the paint when only the coating is highlighted
        self.paint.strata.highlight = True
        paint = self.centre(*self.render())
        self.paint.strata.highlight = False
        self.coating.strata.highlight = True
        coating = self.centre(*self.render())
        self.assertGreater(paint[2], paint[1], f"viridis starts purple: {paint}")
        self.assertGreater(coating[1], coating[2], f"viridis ends yellow: {coating}")
        self.assertGreater(coating[0], paint[0] + 60)

    def test_legend_is_drawn_into_the_render_on_request(self):
        self.scene.strata.measure_legend = True
        pixels, width = self.render()
        corner = [tuple(round(v * 255) for v in pixels[4 * ((width - 20) + (width - 20) * width) :][:3])]
        self.assertEqual(corner[0], (255, 255, 255), "the legend's white card sits in the top-right corner")
        self.scene.strata.measure_legend = False
        pixels, width = self.render()
        corner = tuple(round(v * 255) for v in pixels[4 * ((width - 20) + (width - 20) * width) :][:3])
        self.assertNotEqual(corner, (255, 255, 255))


if __name__ == "__main__":
    unittest.main()

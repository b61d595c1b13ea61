"""The section plane from Blender: strata.add_section, strata.export_section, its files, its errors.

Nested UV spheres (Blender's own primitive) are cut by a section empty; the tests assert on the
SVG and JSON a user gets: loop counts, perimeters and areas, band areas, the refusals.
"""

import json
import math
import os
import shutil
import subprocess
import unittest
from xml.etree import ElementTree

import bpy

from helpers import reset_scene, temp_dir
from test_export import CURA_DEFINITION, filament_mm3


def add_sphere(name, radius, layer_index, tint, segments=256, rings=128):
    bpy.ops.mesh.primitive_uv_sphere_add(segments=segments, ring_count=rings, radius=radius)
    obj = bpy.context.active_object
    obj.name = name
    obj.strata.is_layer = True
    obj.strata.layer_index = layer_index
    obj.strata.tint = tint
    return obj


def nested_spheres(segments=256, unit_mm=1.0):
    """Radii 1.0, 0.8, 0.6 scene units (1 unit = unit_mm millimetres) around the origin, outermost first."""
    scene = reset_scene()
    scene.unit_settings.scale_length = 0.001 * unit_mm
    return [add_sphere(name, r, i, tint, segments=segments)
            for i, (name, r, tint) in enumerate((("Glaze", 1.0, (1.0, 0.0, 0.0)), ("Coating", 0.8, (0.0, 1.0, 0.0)),
                                                 ("Core", 0.6, (0.0, 0.0, 1.0))))]


class SectionTest(unittest.TestCase):
    def setUp(self):
        self.folder = temp_dir("section")

    def tearDown(self):
        shutil.rmtree(self.folder, ignore_errors=True)

    def export(self, **kwargs):
        path = os.path.join(self.folder, "cut.svg")
        bpy.ops.strata.export_section(filepath=path, **kwargs)
        with open(os.path.join(self.folder, "cut.json"), encoding="utf-8") as f:
            return json.load(f), path

    def test_add_section_places_a_level_plane_through_the_artifact(self):
        nested_spheres(segments=32)
        bpy.ops.strata.add_section()
        plane = bpy.context.active_object
        self.assertTrue(plane.strata.is_section)
        self.assertEqual(plane.type, "EMPTY")
        self.assertEqual(plane.empty_display_type, "SINGLE_ARROW")
        self.assertAlmostEqual(plane.location.length, 0.0, places=5)
        self.assertGreater(plane.empty_display_size, 1.0)

    def test_nested_spheres_cut_through_the_centre_give_three_circles(self):
        # the test: perimeters 2 pi r and areas pi r^2 within 0.2 % at 256 segments
        nested_spheres()
        bpy.ops.strata.add_section()
        report, svg = self.export()
        layers = report["layers"]
        self.assertEqual([l["name"] for l in layers], ["Glaze", "Coating", "Core"])
        self.assertEqual(sum(l["loop_count"] for l in layers), 3)
        for layer, r, inner in zip(layers, (1.0, 0.8, 0.6), (0.8, 0.6, 0.0)):
            (loop,) = layer["loops"]
            self.assertAlmostEqual(loop["length_mm"] / (2 * math.pi * r), 1.0, delta=0.002)
            self.assertAlmostEqual(loop["area_mm2"] / (math.pi * r * r), 1.0, delta=0.002)
            self.assertAlmostEqual(layer["band_area_mm2"], math.pi * (r * r - inner * inner), delta=0.002 * math.pi)
            self.assertTrue(layer["closed"])
        with open(svg, encoding="utf-8") as f:
            text = f.read()
        root = ElementTree.fromstring(text)  # well-formed: any SVG viewer opens it
        self.assertTrue(root.attrib["width"].endswith("mm"))
        names = [g.attrib.get("data-name") for g in root if g.tag.endswith("}g")]
        self.assertEqual(names[:3], ["Glaze", "Coating", "Core"])
        for name in ("Glaze", "Coating", "Core"):
            self.assertIn(name, text)
        self.assertIn('fill="#ff0000"', text)  # the outer layer's tint
        self.assertIn('id="scale-bar"', text)

    def test_the_section_moves_and_turns_with_its_empty(self):
        nested_spheres(segments=128)
        bpy.ops.strata.add_section()
        plane = bpy.context.active_object
        plane.location.z = 0.5
        plane.rotation_euler = (math.pi, 0.0, 0.0)  # the arrow points down: the upper cap is kept
        bpy.context.view_layer.update()
        report, _ = self.export()
        r = math.sqrt(1.0 - 0.25)
        (loop,) = report["layers"][0]["loops"]
        self.assertAlmostEqual(loop["area_mm2"] / (math.pi * r * r), 1.0, delta=0.003)
        self.assertAlmostEqual(report["plane"]["origin_mm"][2], 0.5, places=5)
        self.assertAlmostEqual(report["plane"]["removed_side"][2], -1.0, places=5)

    def test_a_plane_that_misses_writes_empty_files_and_a_warning(self):
        nested_spheres(segments=32)
        bpy.ops.strata.add_section()
        bpy.context.active_object.location.z = 5.0
        bpy.context.view_layer.update()
        report, svg = self.export()  # no RuntimeError: a warning
        self.assertTrue(report["empty"])
        self.assertIn("does not cut", report["notes"][0])
        self.assertTrue(os.path.isfile(svg))

    def test_a_zero_scale_section_is_refused_and_nothing_is_written(self):
        nested_spheres(segments=32)
        bpy.ops.strata.add_section()
        bpy.context.active_object.scale = (1.0, 0.0, 1.0)
        bpy.context.view_layer.update()
        with self.assertRaises(RuntimeError) as raised:
            bpy.ops.strata.export_section(filepath=os.path.join(self.folder, "cut.svg"))
        self.assertIn("scale", str(raised.exception))
        self.assertIn("Strata Section", str(raised.exception))
        self.assertEqual(os.listdir(self.folder), [])

    def test_without_a_section_or_with_a_wrong_file_it_says_what_to_do(self):
        nested_spheres(segments=32)
        with self.assertRaises(RuntimeError) as raised:
            bpy.ops.strata.export_section(filepath=os.path.join(self.folder, "cut.svg"))
        self.assertIn("Add Section", str(raised.exception))
        bpy.ops.strata.add_section()
        with self.assertRaises(RuntimeError) as raised:
            bpy.ops.strata.export_section(filepath=os.path.join(self.folder, "cut.png"))
        self.assertIn(".svg", str(raised.exception))
        self.assertEqual(os.listdir(self.folder), [])

    def test_an_open_layer_is_drawn_open_with_a_note(self):
        layers = nested_spheres(segments=64)
        outer = layers[0]
        # tear the outer sphere: delete the faces of one meridian strip
        mesh = outer.data
        import bmesh

        bm = bmesh.new()
        bm.from_mesh(mesh)
        strip = [f for f in bm.faces if all(v.co.x > 0.0 and abs(v.co.y) < 0.15 for v in f.verts)]
        bmesh.ops.delete(bm, geom=strip, context="FACES")
        bm.to_mesh(mesh)
        bm.free()
        bpy.ops.strata.add_section()
        report, _ = self.export()
        glaze = report["layers"][0]
        self.assertEqual(glaze["loop_count"], 0)
        self.assertEqual(glaze["open_polyline_count"], 1)
        self.assertFalse(glaze["closed"])
        self.assertTrue(any("open" in n for n in glaze["notes"]))
        self.assertEqual(report["layers"][1]["loop_count"], 1)  # the others are capped as before



class SectionPrintTest(unittest.TestCase):
    def setUp(self):
        self.folder = temp_dir("section_print")

    def tearDown(self):
        shutil.rmtree(self.folder, ignore_errors=True)

    def test_every_band_is_written_closed_and_admesh_and_cura_accept_it(self):
        nested_spheres(segments=64, unit_mm=10.0)  # radii 10, 8 and 6 mm
        bpy.ops.strata.add_section()
        self.assertEqual(bpy.ops.strata.export_section_print(directory=self.folder), {"FINISHED"})
        with open(os.path.join(self.folder, "section_print.json"), encoding="utf-8") as f:
            report = json.load(f)
        self.assertTrue(report["watertight"])
        self.assertEqual([b["name"] for b in report["bands"]], ["Glaze", "Coating", "Core"])
        self.assertEqual(sorted(os.listdir(self.folder)), ["band0_Glaze.stl", "band1_Coating.stl", "band2_Core.stl",
                                                           "section.3mf", "section_print.json"])
        for band, r, inner in zip(report["bands"], (10.0, 8.0, 6.0), (8.0, 6.0, 0.0)):
            self.assertAlmostEqual(band["cap_area_mm2"] / (math.pi * (r * r - inner * inner)), 1.0, delta=0.01)
            stl = os.path.join(self.folder, band["stl"])
            if shutil.which("admesh"):
                out = subprocess.run(["admesh", "-e", "-d", stl], capture_output=True, text=True).stdout
                self.assertRegex(out, r"Number of parts\s*:\s*1\b")
                self.assertRegex(out, r"Backwards edges\s*:\s*0\b")
                self.assertRegex(out, r"Total disconnected facets\s*:\s*0\b")
            if shutil.which("CuraEngine") and os.path.isfile(CURA_DEFINITION):
                gcode = stl + ".gcode"
                with open(os.path.join(self.folder, "cura.log"), "w") as log:
                    subprocess.run(["CuraEngine", "slice", "-j", CURA_DEFINITION, "-s", "center_object=true",
                                    "-o", gcode, "-e0", "-l", stl], stdout=log, stderr=subprocess.STDOUT,
                                   check=True, timeout=300)
                self.assertGreater(filament_mm3(gcode), 50.0, band["name"])

    def test_an_open_layer_is_refused_and_nothing_is_written(self):
        layers = nested_spheres(segments=32)
        import bmesh

        bm = bmesh.new()
        bm.from_mesh(layers[1].data)
        bm.faces.ensure_lookup_table()
        bmesh.ops.delete(bm, geom=[bm.faces[0]], context="FACES")
        bm.to_mesh(layers[1].data)
        bm.free()
        bpy.ops.strata.add_section()
        target = os.path.join(self.folder, "print")
        with self.assertRaises(RuntimeError) as raised:
            bpy.ops.strata.export_section_print(directory=target)
        self.assertIn("'Coating' is not closed", str(raised.exception))
        self.assertFalse(os.path.exists(target))


if __name__ == "__main__":
    unittest.main()

"""Validate Layers in Blender: each defect fixture is found and counted in the stored report that the
panel and the print export read; Make Layers orders by CGAL nesting and falls back to bounding
volume with a warning for open meshes."""

import json
import os
import tempfile
import threading
import time
import unittest

import bmesh
import bpy
from mathutils import Matrix

import helpers
from strata import _strata, validation

HERE = os.path.dirname(os.path.abspath(__file__))
EXAMPLE = os.path.join(HERE, "..", "data", "manifest_example", "manifest.json")


def reset_scene():
    """helpers.reset_scene() plus metres as scene units (other tests may change the unit scale)."""
    scene = helpers.reset_scene()
    scene.unit_settings.scale_length = 1.0
    return scene


def add_sphere(name, radius, location=(0.0, 0.0, 0.0), layer_index=None):
    bpy.ops.mesh.primitive_uv_sphere_add(radius=radius, location=location, segments=24, ring_count=12)
    obj = bpy.context.active_object
    obj.name = obj.data.name = name
    if layer_index is not None:
        obj.strata.is_layer = True
        obj.strata.layer_index = layer_index
    return obj


def edit(obj, change):
    mesh = bmesh.new()
    mesh.from_mesh(obj.data)
    change(mesh)
    mesh.to_mesh(obj.data)
    mesh.free()
    obj.data.update()


def delete_one_face(mesh):
    mesh.faces.ensure_lookup_table()
    bmesh.ops.delete(mesh, geom=[mesh.faces[0]], context="FACES_ONLY")


def validate():
    result = bpy.ops.strata.validate_layers()
    report = validation.last_report(bpy.context.scene)
    return result, report


class ValidateOperatorTest(unittest.TestCase):
    def setUp(self):
        reset_scene()
        bpy.context.scene.pop(validation.SCENE_KEY, None)

    def test_imported_example_is_valid_and_nested_at_every_epoch_shown(self):
        self.assertEqual(bpy.ops.strata.import_artifact(filepath=EXAMPLE), {"FINISHED"})
        for epoch in (0.0, 150.0):
            bpy.context.scene.strata.epoch = epoch
            bpy.context.view_layer.update()
            result, report = validate()
            self.assertEqual(result, {"FINISHED"})
            self.assertTrue(report["ok"], json.dumps(report)[:400])
            self.assertEqual([layer["name"] for layer in report["layers"]], ["Paint", "Coating", "Core"])
            self.assertEqual([p["nesting"] for p in report["pairs"]], ["INSIDE", "INSIDE"])
            self.assertEqual(report["epoch"], epoch)
        # at epoch 150 the coating is its coarser variant: validation saw the mesh shown
        self.assertEqual(report["layers"][1]["vertex_count"], 62)

    def test_open_inverted_and_self_intersecting_layers_are_each_found(self):
        outer = helpers.add_cube("Open", size=8.0, layer_index=0)
        edit(outer, delete_one_face)
        inverted = helpers.add_cube("Inverted", size=6.0, layer_index=1)
        inverted.data.flip_normals()
        crossing = helpers.add_cube("Crossing", size=2.0, layer_index=2)
        edit(crossing, lambda m: bmesh.ops.create_cube(m, size=2.0, matrix=Matrix.Translation((1.0, 0.5, 0.25))))
        result, report = validate()
        self.assertEqual(result, {"FINISHED"})
        open_layer, inverted_layer, crossing_layer = report["layers"]
        self.assertEqual(open_layer["border_edges"], 4)
        self.assertFalse(open_layer["closed"])
        self.assertEqual(open_layer["orientation"], "UNKNOWN")
        self.assertEqual(inverted_layer["orientation"], "INWARD")
        self.assertTrue(inverted_layer["closed"])
        self.assertGreater(crossing_layer["self_intersections"], 0)
        self.assertFalse(report["ok"])
        self.assertEqual(report["pairs"][0]["nesting"], "UNKNOWN")  # the outer layer is open
        self.assertEqual(report["pairs"][1]["nesting"], "INSIDE")  # inside out, but still around it
        self.assertEqual(validation.summary(open_layer)[1], "ERROR")
        self.assertIn("4 open edges", validation.summary(open_layer)[0])

    def test_intersecting_and_separate_neighbours_are_not_nested(self):
        helpers.add_cube("Outer", size=2.0, layer_index=0)
        helpers.add_cube("Poking", size=1.0, location=(0.8, 0.0, 0.0), layer_index=1)
        helpers.add_cube("Away", size=0.5, location=(5.0, 0.0, 0.0), layer_index=2)
        _, report = validate()
        first, second = report["pairs"]
        self.assertGreater(first["intersections"], 0)
        self.assertEqual(first["nesting"], "NOT_INSIDE")
        self.assertEqual(second["intersections"], 0)
        self.assertEqual(second["nesting"], "NOT_INSIDE")
        self.assertEqual(second["components_outside"], 1)
        self.assertEqual(validation.pair_summary(first)[1], "ERROR")

    def test_layer_of_several_objects_is_validated_as_one_surface(self):
        helpers.add_cube("Shell", size=4.0, layer_index=0)
        helpers.add_cube("Inner A", size=1.0, location=(-1.0, 0.0, 0.0), layer_index=1)
        helpers.add_cube("Inner B", size=1.0, location=(1.0, 0.0, 0.0), layer_index=1)
        _, report = validate()
        self.assertEqual(len(report["layers"]), 2)
        self.assertEqual(sorted(report["layers"][1]["objects"]), ["Inner A", "Inner B"])
        self.assertEqual(report["layers"][1]["components"], 2)
        self.assertTrue(report["ok"])

    def test_report_is_stored_for_the_print_export(self):
        helpers.add_cube("Only", size=2.0, layer_index=0)
        self.assertIsNone(validation.last_report(bpy.context.scene))
        report = validation.validate_scene(bpy.context.scene, bpy.context.evaluated_depsgraph_get())
        self.assertEqual(validation.last_report(bpy.context.scene), report)
        json.dumps(report)  # plain JSON data for report.json
        self.assertEqual(report["layers"][0]["triangle_count"], 12)


class WorkerThreadTest(unittest.TestCase):
    """What the operator's modal path does: native validation on a worker thread, progress and Esc
    polled from the main thread (the modal path itself needs a window: invoke in --background
    runs execute)."""

    @classmethod
    def setUpClass(cls):
        reset_scene()
        bpy.ops.strata.add_sample_artifact(kind="PLATES", detail=1)
        _, _, cls.meshes = validation.gather(bpy.context.scene, bpy.context.evaluated_depsgraph_get())

    def run_in_thread(self, cancel_after=None):
        progress, outcome = _strata.Progress(), {}

        def work():
            try:
                outcome["report"] = _strata.validate_layers(self.meshes, progress=progress)
            except _strata.Cancelled:
                outcome["cancelled"] = True

        thread = threading.Thread(target=work)
        started = time.perf_counter()
        thread.start()
        seen = []
        while thread.is_alive():
            seen.append(progress.fraction)  # the main thread stays free while the GIL is released
            if cancel_after is not None and time.perf_counter() - started > cancel_after:
                progress.cancel()
            time.sleep(0.01)
        thread.join()
        return outcome, seen, progress

    def test_worker_thread_reports_monotonic_progress_up_to_one(self):
        outcome, seen, progress = self.run_in_thread()
        self.assertTrue(outcome["report"]["ok"])
        self.assertGreater(len(seen), 3, "the main thread polled while the worker ran")
        self.assertEqual(seen, sorted(seen))
        self.assertEqual(progress.fraction, 1.0)

    def test_cancel_from_the_main_thread_stops_the_worker(self):
        outcome, _, _ = self.run_in_thread(cancel_after=0.05)
        self.assertTrue(outcome.get("cancelled"))
        self.assertNotIn("report", outcome)


class FakeLayout:
    """Records what a panel's draw() puts on screen (labels with their icons)."""

    def __init__(self, lines=None):
        self.lines = [] if lines is None else lines
        self.enabled = True
        self.use_property_split = False

    def row(self, **_kwargs):
        return FakeLayout(self.lines)

    column = box = row

    def label(self, text="", icon="NONE"):
        self.lines.append((icon, text))

    def operator(self, idname, **_kwargs):
        self.lines.append(("OPERATOR", idname))

    def prop(self, _data, name, **_kwargs):
        self.lines.append(("PROP", name))


class ValidationPanelTest(unittest.TestCase):
    def draw(self):
        panel = type("Panel", (), {"layout": FakeLayout()})()
        validation.STRATA_PT_validation.draw(panel, bpy.context)
        return [(icon, text.strip()) for icon, text in panel.layout.lines]  # details are indented under their layer

    def test_panel_shows_per_layer_icons_and_counts(self):
        reset_scene()
        bpy.context.scene.pop(validation.SCENE_KEY, None)
        outer = helpers.add_cube("Outer", size=4.0, layer_index=0)
        edit(outer, delete_one_face)
        helpers.add_cube("Inner", size=1.0, layer_index=1)
        self.assertIn(("INFO", "Not validated yet"), self.draw())
        validate()
        lines = self.draw()
        self.assertIn(("OPERATOR", "strata.validate_layers"), lines)
        self.assertIn(("ERROR", "Outer"), lines)
        self.assertIn(("NONE", "4 open edges"), lines)
        self.assertIn(("CHECKMARK", "Inner"), lines)
        self.assertTrue(any(icon == "QUESTION" and "nesting of 'Inner' unknown" in text for icon, text in lines), lines)
        self.assertIn(("NONE", "12 tris, 0 open edges"), lines)  # the inner cube's counts, short enough for the sidebar
        self.assertIn(("NONE", "0 self-intersections"), lines)


class BindingArgumentTest(unittest.TestCase):
    def test_bad_arguments_raise_strata_errors_naming_them(self):
        from array import array

        good = {"positions": array("f", [0, 0, 0, 1, 0, 0, 0, 1, 0]), "tri_vertices": array("i", [0, 1, 2])}
        cases = [
            (lambda: _strata.validate_layers("not a list"), "layers: must be a list of mesh dicts, got a str"),
            (lambda: _strata.validate_layers([good, 5]), "layers[1]: must be a dict, got an int"),
            (lambda: _strata.validate_layers([{"positions": good["positions"]}]), "layers[0].tri_vertices: is required"),
            (lambda: _strata.validate_layers([{**good, "tri_vertices": array("i", [0, 1, 7])}]), "layers[0]: triangle 0 uses vertex 7"),
            (lambda: _strata.validate_layers([good], max_pairs=0), "max_pairs"),
            (lambda: _strata.validate_layers([good], time_budget=-1.0), "time_budget"),
            (lambda: _strata.nesting_order([{**good, "positions": array("d", [0.0] * 9)}]), "meshes[0].positions: must hold float32"),
            (lambda: _strata.height_to_normal(array("f", [0.0] * 8), 2, 2, size_u=1.0, size_v=1.0), "pixels: has 2 RGBA pixels"),
            (lambda: _strata.height_to_normal(array("f", [0.0] * 16), 2, 2, size_u=0.0, size_v=1.0), "size_u"),
            (lambda: _strata.height_file_to_normal("/nonexistent/height.png", size_u=1.0, size_v=1.0), "height.png"),
        ]
        for call, fragment in cases:
            with self.subTest(fragment=fragment):
                with self.assertRaises(_strata.Error) as caught:
                    call()
                self.assertIn(fragment, str(caught.exception))
        with self.assertRaises(TypeError):
            _strata.validate_layers([good], progress="no")

    def test_an_empty_layer_list_gives_an_empty_valid_report(self):
        self.assertEqual(_strata.validate_layers([]), {"layers": [], "pairs": [], "ok": True})


class CommandLineTest(unittest.TestCase):
    def test_cli_validate_prints_writes_json_and_returns_findings_code(self):
        reset_scene()
        helpers.add_cube("Outer", size=2.0, layer_index=0)
        helpers.add_cube("Poking", size=1.0, location=(0.8, 0.0, 0.0), layer_index=1)
        path = os.path.join(tempfile.mkdtemp(prefix="strata_cli_"), "validation.json")
        self.assertEqual(validation.cli_validate([path]), 2)
        with open(path, encoding="utf-8") as handle:
            self.assertEqual(json.load(handle)["pairs"][0]["nesting"], "NOT_INSIDE")
        bpy.data.objects["Poking"].location.x = 0.0
        bpy.context.view_layer.update()
        self.assertEqual(validation.cli_validate([]), 0)


class MakeLayersNestingTest(unittest.TestCase):
    def setUp(self):
        reset_scene()

    def test_make_layers_orders_by_containment_not_by_size(self):
        # by bounding volume the inner sphere (0.8) would come before the separate small one (0.5)
        inner = add_sphere("Inner", 0.8)
        apart = add_sphere("Apart", 0.5, location=(5.0, 0.0, 0.0))
        outer = add_sphere("Outer", 1.0)
        helpers.select_only([inner, apart, outer])
        self.assertEqual(bpy.ops.strata.make_layers(), {"FINISHED"})
        self.assertEqual([outer.strata.layer_index, apart.strata.layer_index, inner.strata.layer_index], [0, 1, 2])

    def test_open_mesh_falls_back_to_bounding_volume_with_a_warning(self):
        outer = add_sphere("Outer", 1.0)
        edit(outer, delete_one_face)
        inner = add_sphere("Inner", 0.5)
        order, warning = validation.nesting_order(bpy.context, [inner, outer])
        self.assertEqual(order, [1, 0])
        self.assertIn("'Outer'", warning)
        self.assertIn("bounding volume", warning)
        helpers.select_only([inner, outer])
        self.assertEqual(bpy.ops.strata.make_layers(), {"FINISHED"})
        self.assertEqual((outer.strata.layer_index, inner.strata.layer_index), (0, 1))


if __name__ == "__main__":
    unittest.main()

"""The manifest reader (addon/pure/manifest.py) without Blender: the example parses completely, and every
malformed field, escaping path, missing or wrong-type file gives one message naming the field.

Runs inside Blender through runner.py, and with plain Python too:
    python3 -m unittest discover -s tests/blender -p test_manifest.py
"""

import importlib.util
import json
import os
import shutil
import tempfile
import unittest

try:  # Debian's python3-jsonschema, for the system Python that Debian's Blender 3.4 runs on
    import jsonschema
except ImportError:
    jsonschema = None

HERE = os.path.dirname(os.path.abspath(__file__))
EXAMPLE = os.path.join(HERE, "..", "data", "manifest_example")


def _manifest_module():
    try:
        from strata import manifest  # inside Blender: the staged add-on

        return manifest
    except ImportError:
        path = os.path.join(HERE, "..", "..", "addon", "pure", "manifest.py")
        spec = importlib.util.spec_from_file_location("strata_manifest", path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module


manifest = _manifest_module()


def example_data():
    with open(os.path.join(EXAMPLE, "manifest.json"), encoding="utf-8") as handle:
        return json.load(handle)


# (change to the example manifest, the message fragment it must give); also run through the
# import operator by test_import.py, which checks that the scene is left unchanged
MALFORMED_FIELDS = [
    (lambda d: d.pop("strata_manifest"), "strata_manifest: is required"),
    (lambda d: d.update(strata_manifest=2), "strata_manifest: version 2 is not supported"),
    (lambda d: d.update(strata_manifest="1"), "strata_manifest: must be the format version number"),
    (lambda d: d.update(colour="red"), "colour: unknown key"),
    (lambda d: d.update(name=""), "name: must not be empty"),
    (lambda d: d.update(unit="furlong"), "unit: must be one of"),
    (lambda d: d.update(up_axis="X"), "up_axis: must be 'Y' or 'Z'"),
    (lambda d: d.update(layers={}), "layers: must be a list, got an object"),
    (lambda d: d.update(layers=[]), "layers: must name at least one layer"),
    (lambda d: d["layers"][0].update(meshh="x.obj"), "layers[0].meshh: unknown key"),
    (lambda d: d["layers"][1].pop("name"), "layers[1].name: is required"),
    (lambda d: d["layers"][2].pop("mesh"), "layers[2].mesh: is required"),
    (lambda d: d["layers"][1].update(name="Paint"), "layers[1].name: 'Paint' is used by another layer"),
    (lambda d: d["layers"][0].update(tint=[1, 0]), "layers[0].tint: must be a list of three numbers"),
    (lambda d: d["layers"][0].update(tint=[1, 2, 0]), "layers[0].tint[1]: must be at most 1"),
    (lambda d: d["layers"][0].update(tint_strength="high"), "layers[0].tint_strength: must be a number, got a string"),
    (lambda d: d["layers"][0].update(highlight=1), "layers[0].highlight: must be true or false"),
    (lambda d: d["layers"][0].update(normal_strength=-1), "layers[0].normal_strength: must be at least 0"),
    (lambda d: d["layers"][0].update(epochs={}), "layers[0].epochs: must be a list"),
    (lambda d: d["layers"][0]["epochs"][1].pop("time"), "layers[0].epochs[1].time: is required"),
    (lambda d: d["layers"][0]["epochs"][2].update(time=50), "layers[0].epochs[2].time: must be greater than"),
    (lambda d: d["layers"][0]["epochs"][1].update(when=3), "layers[0].epochs[1].when: unknown key"),
    (lambda d: d["layers"][1]["epochs"][1].update(textures={"roughness": "textures/paint_roughness.png"}),
     "layers[1].epochs[1].textures.roughness: the layer has no textures.roughness"),
    (lambda d: d["layers"][0]["textures"].update(albedo="textures/paint_color.png"),
     "layers[0].textures.albedo: unknown key"),
    (lambda d: d["layers"][0]["textures"]["roughness"].update(color_space="XYZ"),
     "layers[0].textures.roughness.color_space: must be one of"),
    (lambda d: d["layers"][0]["textures"]["roughness"].pop("path"), "layers[0].textures.roughness.path: is required"),
    (lambda d: d["layers"][0]["textures"].update(normal=7), "layers[0].textures.normal: must be an object, got a number"),
    (lambda d: d["layers"][1].pop("textures"), "layers[1].height_to_normal: needs a height map"),
    (lambda d: d["layers"][1]["height_to_normal"].update(size=[-1, 2]),
     "layers[1].height_to_normal.size[0]: must be greater than 0"),
    (lambda d: d["layers"][1]["height_to_normal"].update(size=3), "layers[1].height_to_normal.size: must be a list of two"),
    (lambda d: d["layers"][1]["textures"].update(normal="textures/paint_normal.png"),
     "layers[1].height_to_normal: would replace textures.normal"),
    (lambda d: d["layers"][1]["epochs"][1].update(mesh="paint.gltf"), "layers[1].epochs[1].mesh: file 'paint.gltf' does not exist"),
]


# the malformed cases a JSON Schema cannot state: names unique across layers, epochs in time
# order, references between fields, files on disk. The schema accepts them; only the reader refuses.
READER_ONLY_RULES = {
    "layers[1].name: 'Paint' is used by another layer",
    "layers[0].epochs[2].time: must be greater than",
    "layers[1].epochs[1].textures.roughness: the layer has no textures.roughness",
    "layers[1].height_to_normal: needs a height map",
    "layers[1].height_to_normal: would replace textures.normal",
    "layers[1].epochs[1].mesh: file 'paint.gltf' does not exist",
}


def _schema_validator():
    with open(os.path.join(HERE, "..", "..", "docs", "manifest.schema.json"), encoding="utf-8") as handle:
        schema = json.load(handle)
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def _error_fields(error):
    """The fields a jsonschema error is about, as the reader writes them (layers[0].tint[1]): a
    missing or unknown key is named with its parent's path, as the reader names it."""
    parts = list(error.absolute_path)
    if error.validator == "required":
        keys = [key for key in error.validator_value if key not in error.instance]
    elif error.validator == "additionalProperties":
        keys = [key for key in error.instance if key not in error.schema.get("properties", {})]
    else:
        keys = [None]
    fields = []
    for key in keys:
        text = ""
        for part in parts + ([key] if key is not None else []):
            text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else part)
        fields.append(text)
    return fields


def _jsonschema_is_required():
    """Debian's Blender 3.4 runs on the system Python, where setup.sh installs python3-jsonschema;
    the bpy modules' own Pythons have none, and skip the schema checks."""
    try:
        import bpy
    except ImportError:
        return False
    return bpy.app.version < (4, 2, 0)


class ExampleFolder:
    """A copy of the example in a temporary folder, inside a parent folder that has a file of its
    own (the target of escape attempts)."""

    def __init__(self):
        self.parent = tempfile.mkdtemp(prefix="strata_manifest_")
        self.folder = os.path.join(self.parent, "artifact")
        shutil.copytree(EXAMPLE, self.folder)
        with open(os.path.join(self.parent, "outside.obj"), "w", encoding="ascii") as handle:
            handle.write("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
        shutil.copy(os.path.join(EXAMPLE, "textures", "paint_color.png"), os.path.join(self.parent, "outside.png"))

    def write(self, data, name="manifest.json"):
        path = os.path.join(self.folder, name)
        with open(path, "w", encoding="utf-8") as handle:
            if isinstance(data, str):
                handle.write(data)
            else:
                json.dump(data, handle)
        return path

    def remove(self):
        shutil.rmtree(self.parent, ignore_errors=True)


class ExampleManifestTest(unittest.TestCase):
    def test_example_parses_into_three_layers_with_files_settings_and_epochs(self):
        plan = manifest.load(os.path.join(EXAMPLE, "manifest.json"))
        self.assertEqual(plan.name, "Example Vessel")
        self.assertEqual(plan.unit, "cm")
        self.assertAlmostEqual(plan.unit_scale, 0.01)
        self.assertEqual([layer.name for layer in plan.layers], ["Paint", "Coating", "Core"])
        self.assertEqual([layer.mesh_format for layer in plan.layers], ["OBJ", "PLY", "STL"])
        paint, coating, core = plan.layers
        self.assertEqual(sorted(paint.textures), sorted(["base_color", "normal", "roughness", "metallic", "occlusion"]))
        self.assertEqual(paint.textures["base_color"].color_space, "sRGB")
        self.assertEqual(paint.textures["normal"].color_space, "Non-Color")
        self.assertTrue(paint.highlight)
        self.assertEqual(paint.tint, (0.9, 0.62, 0.28))
        self.assertEqual([e.time for e in paint.epochs], [0.0, 100.0, 200.0])
        self.assertIsNone(paint.epochs[0].mesh)
        self.assertTrue(paint.epochs[1].mesh.endswith("paint_eroded.obj"))
        self.assertEqual(list(paint.epochs[2].textures), ["base_color"])
        self.assertEqual(coating.height_to_normal.size, (4.0, 2.0))
        self.assertAlmostEqual(coating.tint_strength, 0.5)
        self.assertEqual(core.epochs, [])
        for path in plan.files():
            self.assertTrue(os.path.isfile(path), path)
            self.assertTrue(os.path.abspath(path).startswith(os.path.realpath(EXAMPLE)), path)

    def test_example_matches_the_documented_json_schema_keys(self):
        with open(os.path.join(HERE, "..", "..", "docs", "manifest.schema.json"), encoding="utf-8") as handle:
            schema = json.load(handle)
        self.assertEqual(set(schema["properties"]), manifest._TOP_KEYS)
        layer = schema["$defs"]["layer"]
        self.assertEqual(set(layer["properties"]), manifest._LAYER_KEYS)
        self.assertEqual(set(schema["$defs"]["epoch"]["properties"]), manifest._EPOCH_KEYS)
        self.assertEqual(set(schema["$defs"]["textures"]["properties"]), set(manifest.MAPS))
        self.assertEqual(schema["properties"]["strata_manifest"]["const"], manifest.VERSION)


class SchemaAgreesWithTheReaderTest(unittest.TestCase):
    """docs/manifest.schema.json run by jsonschema: it accepts the example, refuses every malformed
    case the reader refuses (at the same field), and accepts only the rules it cannot state."""

    def setUp(self):
        if jsonschema is None:
            if _jsonschema_is_required():
                self.fail("jsonschema is missing: scripts/setup.sh installs Debian's python3-jsonschema")
            self.skipTest("no jsonschema in this Python (the Blender 3.4 run checks the schema)")
        self.validator = _schema_validator()

    def test_the_example_is_valid(self):
        self.assertEqual([error.message for error in self.validator.iter_errors(example_data())], [])

    def test_every_malformed_field_is_refused_by_the_schema_at_the_field_the_reader_names(self):
        for change, fragment in MALFORMED_FIELDS:
            with self.subTest(fragment=fragment):
                data = example_data()
                change(data)
                errors = list(self.validator.iter_errors(data))
                if fragment in READER_ONLY_RULES:
                    self.assertEqual([e.message for e in errors], [], "the schema refuses a reader-only rule")
                    continue
                self.assertTrue(errors, "the schema accepts what the reader refuses")
                reader_field = fragment.split(":")[0]
                schema_fields = [field for error in errors for field in _error_fields(error)]
                # the schema may stop at an enclosing field (a oneOf of a path or an object)
                self.assertTrue(any(field and (reader_field == field or reader_field.startswith((field + ".", field + "[")))
                                    for field in schema_fields),
                                f"schema errors at {schema_fields}, reader at {reader_field}")

    def test_reader_only_rules_are_all_malformed_cases(self):
        self.assertLessEqual(READER_ONLY_RULES, {fragment for _, fragment in MALFORMED_FIELDS})


class MalformedManifestTest(unittest.TestCase):
    def setUp(self):
        self.example = ExampleFolder()

    def tearDown(self):
        self.example.remove()

    def assert_refused(self, data, *fragments, name="manifest.json"):
        path = self.example.write(data, name)
        with self.assertRaises(manifest.ManifestError) as caught:
            manifest.load(path)
        message = str(caught.exception)
        for fragment in fragments:
            self.assertIn(fragment, message)
        return message

    def mutated(self, change):
        data = example_data()
        change(data)
        return data

    def test_every_malformed_field_is_refused_with_a_message_naming_it(self):
        cases = MALFORMED_FIELDS
        for change, fragment in cases:
            with self.subTest(fragment=fragment):
                self.assert_refused(self.mutated(change), fragment)

    def test_missing_and_wrong_type_files_are_refused_naming_the_field(self):
        with open(os.path.join(self.example.folder, "paint.fbx"), "w", encoding="ascii") as handle:
            handle.write("not supported")
        open(os.path.join(self.example.folder, "empty.stl"), "w").close()
        os.mkdir(os.path.join(self.example.folder, "folder.obj"))
        cases = [
            (lambda d: d["layers"][2].update(mesh="nope.stl"), "layers[2].mesh: file 'nope.stl' does not exist"),
            (lambda d: d["layers"][0].update(mesh="paint.fbx"), "layers[0].mesh: 'paint.fbx' is not a mesh file"),
            (lambda d: d["layers"][2].update(mesh="empty.stl"), "layers[2].mesh: file 'empty.stl' is empty"),
            (lambda d: d["layers"][2].update(mesh="folder.obj"), "layers[2].mesh: 'folder.obj' is not a file"),
            (lambda d: d["layers"][0]["textures"].update(normal="textures/none.png"),
             "layers[0].textures.normal: file 'textures/none.png' does not exist"),
            (lambda d: d["layers"][0]["textures"].update(normal="paint.obj"),
             "layers[0].textures.normal: 'paint.obj' is not an image file"),
            (lambda d: d["layers"][0]["epochs"][1].update(mesh="gone.obj"), "layers[0].epochs[1].mesh: file 'gone.obj' does not exist"),
        ]
        for change, fragment in cases:
            with self.subTest(fragment=fragment):
                self.assert_refused(self.mutated(change), fragment)

    def test_paths_that_leave_the_manifest_folder_are_refused(self):
        outside = os.path.join(self.example.parent, "outside.obj")
        cases = [
            ("../outside.obj", "leaves the manifest's folder"),
            ("textures/../../outside.obj", "leaves the manifest's folder"),
            ("..\\outside.obj", "leaves the manifest's folder"),
            (outside, "is an absolute path"),
            ("/etc/hostname.obj", "is an absolute path"),
            ("C:\\artifact\\paint.obj", "is an absolute path"),
            ("\\\\server\\share\\paint.obj", "is an absolute path"),
        ]
        for path, fragment in cases:
            with self.subTest(path=path):
                self.assert_refused(self.mutated(lambda d: d["layers"][0].update(mesh=path)), "layers[0].mesh:", fragment)
        texture = self.mutated(lambda d: d["layers"][0]["textures"].update(base_color="../outside.png"))
        self.assert_refused(texture, "layers[0].textures.base_color:", "leaves the manifest's folder")

    @unittest.skipUnless(hasattr(os, "symlink"), "needs symbolic links")
    def test_symbolic_links_leading_outside_the_folder_are_refused(self):
        os.symlink(os.path.join(self.example.parent, "outside.obj"), os.path.join(self.example.folder, "link.obj"))
        os.symlink(self.example.parent, os.path.join(self.example.folder, "up"))
        self.assert_refused(self.mutated(lambda d: d["layers"][0].update(mesh="link.obj")),
                            "layers[0].mesh:", "is a link that leads outside")
        self.assert_refused(self.mutated(lambda d: d["layers"][0]["textures"].update(base_color="up/outside.png")),
                            "layers[0].textures.base_color:", "is a link that leads outside")

    def test_a_symbolic_link_that_stays_inside_the_folder_is_accepted(self):
        if not hasattr(os, "symlink"):
            self.skipTest("needs symbolic links")
        os.symlink(os.path.join(self.example.folder, "paint.obj"), os.path.join(self.example.folder, "alias.obj"))
        plan = manifest.load(self.example.write(self.mutated(lambda d: d["layers"][0].update(mesh="alias.obj"))))
        self.assertTrue(plan.layers[0].mesh.endswith("paint.obj"))

    def test_broken_json_names_the_line_and_column(self):
        message = self.assert_refused('{"strata_manifest": 1,\n "name": "x",\n "layers": [}', "is not valid JSON",
                                      "line 3")
        self.assertIn("column", message)

    def test_non_numbers_and_non_objects_are_refused(self):
        self.assert_refused('{"strata_manifest": 1, "name": "x", "layers": [{"name": "a", "mesh": "paint.obj", '
                            '"tint_strength": NaN}]}', "NaN")
        self.assert_refused("[1, 2]", "must be an object, got a list")

    def test_missing_manifest_file_is_refused(self):
        with self.assertRaises(manifest.ManifestError) as caught:
            manifest.load(os.path.join(self.example.folder, "absent.json"))
        self.assertIn("does not exist", str(caught.exception))


class EpochWeightsTest(unittest.TestCase):
    def test_hat_weights_interpolate_linearly_and_clamp_outside(self):
        times = [0.0, 100.0, 200.0]
        self.assertEqual(manifest.hat_weights(times, -50), [1.0, 0.0, 0.0])
        self.assertEqual(manifest.hat_weights(times, 50), [0.5, 0.5, 0.0])
        self.assertEqual(manifest.hat_weights(times, 175), [0.0, 0.25, 0.75])
        self.assertEqual(manifest.hat_weights(times, 900), [0.0, 0.0, 1.0])

    def test_driver_expressions_equal_the_weights(self):
        times = [-30.0, 0.0, 12.5, 100.0]
        for t in (-100, -30, -10, 0, 5, 12.5, 50, 100, 1000):
            weights = manifest.hat_weights(times, t)
            for k in range(len(times)):
                value = eval(manifest.hat_expression(times, k), {"__builtins__": {}}, {"e": t, "min": min, "max": max})
                self.assertAlmostEqual(value, weights[k], msg=f"t={t} k={k}")

    def test_nearest_state_prefers_the_earlier_on_a_tie(self):
        self.assertEqual(manifest.nearest_state([0.0, 100.0], 50.0), 0)
        self.assertEqual(manifest.nearest_state([0.0, 100.0], 51.0), 1)


if __name__ == "__main__":
    unittest.main()

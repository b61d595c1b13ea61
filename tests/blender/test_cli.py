"""``blender --command strata``: the command's handler on a saved .blend (render, export,
validate), its exit statuses, and that Blender 4.2+ registers it with the add-on."""

import os
import unittest
from array import array
from contextlib import contextmanager

import bpy

import helpers


def two_nested_cubes_with_a_camera(path):
    scene = helpers.reset_scene()
    helpers.add_cube("Outer", size=2.0, layer_index=0)
    helpers.add_cube("Inner", size=1.0, layer_index=1)
    data = bpy.data.cameras.new("Top")
    data.type = "ORTHO"
    data.ortho_scale = 3.0
    camera = bpy.data.objects.new("Top", data)
    camera.location = (0.0, 0.0, 10.0)
    scene.collection.objects.link(camera)
    scene.camera = camera
    bpy.ops.wm.save_as_mainfile(filepath=path)


@contextmanager
def native_calls_recorded():
    """The native module of render, export and validation, wrapped so that every render,
    export_print and validate_layers call is recorded as (name, threads) in the list yielded."""
    from strata import export, render, validation

    seen = []

    class Recorder:
        def __init__(self, real):
            self._real = real

        def __getattr__(self, name):
            attribute = getattr(self._real, name)
            if name not in ("render", "export_print", "validate_layers"):
                return attribute

            def call(*args, **kwargs):
                seen.append((name, kwargs.get("threads")))
                return attribute(*args, **kwargs)

            return call

    modules = (render, export, validation)
    saved = [m._strata for m in modules]
    try:
        for module in modules:
            module._strata = Recorder(module._strata)
        yield seen
    finally:
        for module, real in zip(modules, saved):
            module._strata = real


class CommandLineTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        from strata import cli

        cls.cli = cli
        cls.folder = helpers.temp_dir("strata_cli_")
        cls.blend = os.path.join(cls.folder, "artifact.blend")
        two_nested_cubes_with_a_camera(cls.blend)

    def tearDown(self):
        helpers.reset_scene()

    def test_blender_with_commands_registers_strata_and_older_ones_do_not(self):
        registered = self.cli._handle is not None
        self.assertEqual(registered, hasattr(bpy.utils, "register_cli_command"))

    def test_render_writes_the_layer_view_of_the_file(self):
        png = os.path.join(self.folder, "view.png")
        self.assertEqual(self.cli.run(["render", self.blend, "--output", png, "--width", "40", "--height", "30"]), 0)
        image = bpy.data.images.load(png)
        self.assertEqual(tuple(image.size), (40, 30))
        pixels = array("f", [0.0]) * (40 * 30 * 4)
        image.pixels.foreach_get(pixels)
        centre = (15 * 40 + 20) * 4
        self.assertGreater(pixels[centre + 3], 0.99)  # the cubes cover the centre
        self.assertEqual(pixels[3], 0.0)  # the corner sees nothing

    def test_export_writes_the_print_files(self):
        folder = os.path.join(self.folder, "print")
        self.assertEqual(self.cli.run(["export", self.blend, "--directory", folder]), 0)
        self.assertTrue(os.path.isfile(os.path.join(folder, "report.json")))
        self.assertTrue(any(name.endswith(".stl") for name in os.listdir(folder)))

    def test_validate_returns_0_for_nested_closed_layers_and_writes_the_report(self):
        report = os.path.join(self.folder, "validation.json")
        self.assertEqual(self.cli.run(["validate", self.blend, "--report", report]), 0)
        self.assertTrue(os.path.getsize(report) > 0)

    def test_the_operators_pass_their_threads_and_default_to_blenders_count(self):
        bpy.ops.wm.open_mainfile(filepath=self.blend)
        with native_calls_recorded() as seen:
            bpy.ops.strata.render_layer_view(width=40, height=30, threads=2)
            bpy.ops.strata.render_layer_view(width=40, height=30)
            bpy.ops.strata.export_print(directory=os.path.join(self.folder, "op_threads"), threads=1)
            bpy.ops.strata.validate_layers(threads=1)
        blenders = bpy.context.scene.render.threads
        self.assertEqual(seen, [("render", 2), ("render", blenders), ("export_print", 1), ("validate_layers", 1)])

    def test_a_missing_file_fails_with_status_1(self):
        self.assertEqual(self.cli.run(["render", os.path.join(self.folder, "nope.blend"), "--output", "x.png"]), 1)

    def test_a_failing_operator_gives_status_1(self):
        self.assertEqual(self.cli.run(["render", self.blend, "--output", os.path.join(self.folder, "x.jpg")]), 1)

    def test_bad_arguments_give_the_usage_status(self):
        self.assertEqual(self.cli.run(["render", self.blend]), os.EX_USAGE)  # --output missing
        self.assertEqual(self.cli.run(["paint", self.blend]), os.EX_USAGE)


if __name__ == "__main__":
    unittest.main()

"""``blender --command strata``: the command's handler on a saved .blend (render, export,
validate), its options as farms use them (--threads, --scene, --camera, --frame, --epoch,
--progress json), its exit statuses, bad input (one line, no partial file), and that Blender
4.2+ registers it with the add-on."""

import io
import json
import os
import unittest
from array import array
from contextlib import contextmanager, redirect_stderr, redirect_stdout

import bpy

import helpers

SIDE = 40  # pixels of the test renders


def two_nested_cubes_with_a_camera(path, *, aging=False):
    """Outer and inner cube layers seen from above by an orthographic camera "Top"; with ``aging``
    the outer cube grows from size 2 at epoch 0 to size 2.8 at epoch 10 (a shape key driven by
    the epoch), and a second camera "Side" and a second scene "Empty" are added."""
    from strata import aging as strata_aging

    scene = helpers.reset_scene()
    for other in [s for s in bpy.data.scenes if s != scene]:
        bpy.data.scenes.remove(other)
    outer = helpers.add_cube("Outer", size=2.0, layer_index=0)
    helpers.add_cube("Inner", size=1.0, layer_index=1)
    add_camera(scene, "Top", (0.0, 0.0, 10.0), (0.0, 0.0, 0.0))
    if aging:
        grown = outer.data.copy()
        grown.vertices.foreach_set("co", [c * 1.4 for v in outer.data.vertices for c in v.co])
        strata_aging.attach(outer, [0.0, 10.0], [None, grown], {}, None, scene)
        side = add_camera(scene, "Side", (10.0, 0.0, 0.0), (1.5707963, 0.0, 1.5707963))
        side.data.ortho_scale = 6.0
        bpy.data.scenes.new("Empty")
    scene.camera = scene.objects["Top"]
    scene.strata.epoch = 0.0  # an earlier test in this Blender may have left the scene at another epoch
    scene.frame_set(1)
    bpy.ops.wm.save_as_mainfile(filepath=path)


def add_camera(scene, name, location, rotation):
    data = bpy.data.cameras.new(name)
    data.type = "ORTHO"
    data.ortho_scale = 3.0
    camera = bpy.data.objects.new(name, data)
    camera.location = location
    camera.rotation_euler = rotation
    scene.collection.objects.link(camera)
    return camera


def covered_pixels(path):
    """(width, height, number of pixels with alpha > 0.5) of a PNG."""
    image = bpy.data.images.load(path, check_existing=False)
    try:
        width, height = image.size
        pixels = array("f", [0.0]) * (width * height * 4)
        image.pixels.foreach_get(pixels)
    finally:
        bpy.data.images.remove(image)
    return width, height, sum(1 for a in pixels[3::4] if a > 0.5)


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


class CommandLineCase(unittest.TestCase):
    aging = False

    @classmethod
    def setUpClass(cls):
        from strata import cli

        cls.cli = cli
        cls.folder = helpers.temp_dir("strata_cli_")
        cls.blend = os.path.join(cls.folder, "artifact.blend")
        two_nested_cubes_with_a_camera(cls.blend, aging=cls.aging)

    def tearDown(self):
        helpers.reset_scene()

    def run_cli(self, *argv):
        """(exit status, stdout, stderr) of the command's handler."""
        out, err = io.StringIO(), io.StringIO()
        with redirect_stdout(out), redirect_stderr(err):
            status = self.cli.run([str(a) for a in argv])
        return status, out.getvalue(), err.getvalue()

    def path(self, *parts):
        return os.path.join(self.folder, *parts)


class CommandLineTest(CommandLineCase):
    def test_blender_with_commands_registers_strata_and_older_ones_do_not(self):
        registered = self.cli._handle is not None
        self.assertEqual(registered, hasattr(bpy.utils, "register_cli_command"))

    def test_render_writes_the_layer_view_of_the_file(self):
        png = self.path("view.png")
        self.assertEqual(self.cli.run(["render", self.blend, "--output", png, "--width", "40", "--height", "30"]), 0)
        image = bpy.data.images.load(png)
        self.assertEqual(tuple(image.size), (40, 30))
        pixels = array("f", [0.0]) * (40 * 30 * 4)
        image.pixels.foreach_get(pixels)
        centre = (15 * 40 + 20) * 4
        self.assertGreater(pixels[centre + 3], 0.99)  # the cubes cover the centre
        self.assertEqual(pixels[3], 0.0)  # the corner sees nothing
        self.assertEqual([n for n in os.listdir(self.folder) if "partial" in n], [])

    def test_export_writes_the_print_files_and_records_the_folder(self):
        folder = self.path("print")
        self.assertEqual(self.cli.run(["export", self.blend, "--directory", folder]), 0)
        self.assertTrue(os.path.isfile(os.path.join(folder, "report.json")))
        self.assertTrue(any(name.endswith(".stl") for name in os.listdir(folder)))
        self.assertEqual(bpy.context.scene.strata.last_export_dir, folder)

    def test_validate_returns_0_for_nested_closed_layers_and_writes_the_report(self):
        report = self.path("validation.json")
        status, out, _err = self.run_cli("validate", self.blend, "--report", report)
        self.assertEqual(status, 0)
        with open(report, encoding="utf-8") as handle:
            self.assertTrue(json.load(handle)["ok"])
        self.assertIn("layer 'Outer': closed, manifold, outward", out)

    def test_frames_give_one_output_each_named_with_hash_padding(self):
        status, _out, _err = self.run_cli("render", self.blend, "--frame", "3..5", "--output",
                                          self.path("frames", "view_####.png"), "--width", SIDE, "--height", SIDE)
        self.assertEqual(status, 0)
        self.assertEqual(sorted(os.listdir(self.path("frames"))), ["view_0003.png", "view_0004.png", "view_0005.png"])
        self.assertEqual(bpy.context.scene.frame_current, 5)

    def test_several_outputs_without_hash_get_the_number_appended_as_blender_does(self):
        status, _out, _err = self.run_cli("render", self.blend, "--frame", "1..2", "--output",
                                          self.path("appended", "view.png"), "--width", SIDE, "--height", SIDE)
        self.assertEqual(status, 0)
        self.assertEqual(sorted(os.listdir(self.path("appended"))), ["view0001.png", "view0002.png"])

    def test_threads_reach_the_native_calls_and_default_to_blenders_count(self):
        with native_calls_recorded() as seen:
            self.assertEqual(self.run_cli("render", self.blend, "--threads", 1, "--output", self.path("t.png"),
                                          "--width", SIDE, "--height", SIDE)[0], 0)
            self.assertEqual(self.run_cli("export", self.blend, "--threads", 3, "--directory", self.path("t"))[0], 0)
            self.assertEqual(self.run_cli("validate", self.blend, "--threads", 2)[0], 0)
            self.assertEqual(self.run_cli("validate", self.blend)[0], 0)
        blenders = bpy.context.scene.render.threads  # -t when given, else the scene's / every core
        self.assertEqual(seen, [("render", 1), ("export_print", 3), ("validate_layers", 2),
                                ("validate_layers", blenders)])

    def test_the_operators_pass_their_threads_and_default_to_blenders_count(self):
        bpy.ops.wm.open_mainfile(filepath=self.blend)
        with native_calls_recorded() as seen:
            bpy.ops.strata.render_layer_view(width=SIDE, height=SIDE, threads=2)
            bpy.ops.strata.render_layer_view(width=SIDE, height=SIDE)
            bpy.ops.strata.export_print(directory=self.path("op_threads"), threads=1)
            bpy.ops.strata.validate_layers(threads=1)
        blenders = bpy.context.scene.render.threads
        self.assertEqual(seen, [("render", 2), ("render", blenders), ("export_print", 1), ("validate_layers", 1)])

    def test_progress_json_is_one_object_per_line_on_stderr(self):
        status, out, err = self.run_cli("render", self.blend, "--frame", "1..2", "--progress", "json", "--output",
                                        self.path("json_##.png"), "--width", SIDE, "--height", SIDE, "--threads", 1)
        self.assertEqual(status, 0)
        events = [json.loads(line) for line in err.splitlines() if line.startswith("{")]
        self.assertEqual([e["event"] for e in events], ["start", "output", "output", "end"])
        self.assertEqual(events[0]["threads"], 1)
        self.assertEqual([e["path"] for e in events[1:3]], [self.path("json_01.png"), self.path("json_02.png")])
        self.assertEqual([e["fraction"] for e in events[1:3]], [0.5, 1.0])
        self.assertEqual(events[-1]["status"], 0)
        self.assertNotIn("{", out)

    def test_a_missing_file_fails_with_status_1_and_one_line(self):
        status, _out, err = self.run_cli("render", self.path("nope.blend"), "--output", self.path("x.png"))
        self.assertEqual(status, 1)
        self.assertEqual(err.strip().count("\n"), 0)
        self.assertIn("no such .blend file", err)

    def test_a_corrupt_blend_fails_with_status_1_and_writes_nothing(self):
        corrupt = self.path("corrupt.blend")
        with open(self.blend, "rb") as source, open(corrupt, "wb") as target:
            target.write(b"\x00garbage" + source.read(2000))
        status, _out, err = self.run_cli("render", corrupt, "--output", self.path("corrupt_out", "x.png"))
        self.assertEqual(status, 1)
        self.assertIn("is not a .blend file", err)
        truncated = self.path("truncated.blend")
        with open(self.blend, "rb") as source, open(truncated, "wb") as target:
            target.write(source.read(3000))  # starts as a .blend, then stops
        status, _out, err = self.run_cli("render", truncated, "--output", self.path("corrupt_out", "x.png"))
        self.assertEqual(status, 1)
        self.assertEqual(err.strip().count("\n"), 0, err)
        self.assertFalse(os.path.exists(self.path("corrupt_out")))

    def test_an_operator_that_cancels_without_an_error_gives_status_1(self):
        # none of Strata's operators does so in the background today; Blender's may (a poll, a job)
        with self.assertRaises(self.cli.CommandError):
            self.cli._operator_result({"CANCELLED"}, "Validate Layers")
        self.cli._operator_result({"FINISHED"}, "Validate Layers")

    def test_a_camera_that_is_not_one_gives_status_1(self):
        status, _out, err = self.run_cli("render", self.blend, "--camera", "Inner", "--output", self.path("x.png"))
        self.assertEqual(status, 1)
        self.assertIn("no camera object 'Inner' (the scene's cameras: 'Top')", err)

    def test_an_unwritable_output_folder_fails_before_writing_anything(self):
        blocker = self.path("a_file")
        with open(blocker, "w", encoding="utf-8") as handle:
            handle.write("in the way")
        status, _out, err = self.run_cli("render", self.blend, "--frame", "1..3", "--output",
                                         os.path.join(blocker, "sub", "view_#.png"))
        self.assertEqual(status, 1)
        self.assertIn("is a file, not a folder", err)
        self.assertEqual(err.strip().count("\n"), 0)
        status, _out, err = self.run_cli("export", self.blend, "--directory", os.path.join(blocker, "print"))
        self.assertEqual(status, 1)
        locked = self.path("locked")
        os.makedirs(locked)
        os.chmod(locked, 0o500)
        try:
            # root writes into read-only folders; /proc refuses everyone
            target = locked if os.geteuid() != 0 else "/proc"
            status, _out, err = self.run_cli("render", self.blend, "--output", os.path.join(target, "out", "v.png"))
            self.assertEqual(status, 1)
            self.assertIn("is not writable", err)
            self.assertEqual(err.strip().count("\n"), 0)
            self.assertFalse(os.path.exists(os.path.join(target, "out")))
            status, _out, err = self.run_cli("export", self.blend, "--directory", os.path.join(target, "print"))
            self.assertEqual(status, 1)
            self.assertIn("is not writable", err)
        finally:
            os.chmod(locked, 0o700)

    def test_bad_arguments_give_the_usage_status_and_one_line(self):
        for argv in (["render", self.blend],  # --output missing
                     ["paint", self.blend],
                     ["render", self.blend, "--output", "x.jpg"],
                     ["render", self.blend, "--output", "x.png", "--colour", "red"],
                     ["render", self.blend, "--output", "x.png", "--frame", "5..1"],
                     ["render", self.blend, "--output", "x.png", "--frame", "1.5"],
                     ["render", self.blend, "--output", "x.png", "--epoch", "soon"],
                     ["render", self.blend, "--output", "x.png", "--threads", "-2"],
                     ["render", self.blend, "--output", "x.png", "--frame", "1..2", "--epoch", "0..1"]):
            status, _out, err = self.run_cli(*argv)
            self.assertEqual(status, os.EX_USAGE, argv)
            self.assertEqual(err.strip().count("\n"), 0, err)
        status, _out, err = self.run_cli("render", self.blend, "--output", "x.png", "--bogus", "--progress", "json")
        self.assertEqual(status, os.EX_USAGE)
        self.assertEqual(json.loads(err)["status"], os.EX_USAGE)

    def test_epoch_without_aging_fails_with_status_1(self):
        status, _out, err = self.run_cli("render", self.blend, "--epoch", "1", "--output", self.path("e.png"))
        self.assertEqual(status, 1)
        self.assertIn("no epochs", err)
        self.assertFalse(os.path.exists(self.path("e.png")))


class CommandLineAgingTest(CommandLineCase):
    aging = True

    def test_an_epoch_range_renders_one_image_per_epoch_showing_that_epoch(self):
        status, _out, err = self.run_cli("render", self.blend, "--epoch", "0..10", "--epoch-step", 5, "--output",
                                         self.path("epochs", "epoch_##.png"), "--width", SIDE, "--height", SIDE)
        self.assertEqual(status, 0, err)
        names = sorted(os.listdir(self.path("epochs")))
        self.assertEqual(names, ["epoch_00.png", "epoch_05.png", "epoch_10.png"])
        covered = [covered_pixels(self.path("epochs", n))[2] for n in names]
        # the outer cube grows with the epoch (size 2, 2.4, 2.8 of the camera's 3)
        self.assertLess(covered[0], covered[1])
        self.assertLess(covered[1], covered[2])
        self.assertAlmostEqual(covered[0] / (SIDE * SIDE), (2.0 / 3.0) ** 2, delta=0.06)
        self.assertAlmostEqual(covered[2] / (SIDE * SIDE), (2.8 / 3.0) ** 2, delta=0.06)

    def test_an_epoch_outside_the_artifacts_fails_before_writing_anything(self):
        status, _out, err = self.run_cli("render", self.blend, "--epoch", "5..15", "--epoch-step", 5, "--output",
                                         self.path("late", "epoch_##.png"))
        self.assertEqual(status, 1)
        self.assertIn("outside the artifact's epochs (0 to 10)", err)
        self.assertFalse(os.path.exists(self.path("late")))

    def test_scene_and_camera_choose_what_is_rendered(self):
        status, _out, err = self.run_cli("render", self.blend, "--camera", "Side", "--output", self.path("side.png"),
                                         "--width", SIDE, "--height", SIDE)
        self.assertEqual(status, 0, err)
        width, height, covered = covered_pixels(self.path("side.png"))
        # from the side camera (ortho scale 6) the size-2 outer cube covers a third of each side
        self.assertAlmostEqual(covered / (SIDE * SIDE), (2.0 / 6.0) ** 2, delta=0.03)
        for action in (["render", "--output", self.path("empty.png")], ["export"], ["validate"]):
            status, _out, err = self.run_cli(action[0], self.blend, "--scene", "Empty", *action[1:])
            self.assertEqual(status, 1)
            self.assertIn("the scene 'Empty' has no layers", err)
        self.assertFalse(os.path.exists(self.path("empty.png")))
        status, _out, err = self.run_cli("render", self.blend, "--scene", "Nowhere", "--output", self.path("n.png"))
        self.assertEqual(status, 1)
        self.assertIn("no scene 'Nowhere'", err)

    def test_export_per_epoch_writes_one_folder_each_with_that_epochs_geometry(self):
        status, _out, err = self.run_cli("export", self.blend, "--epoch", "0..10", "--epoch-step", 10,
                                         "--directory", self.path("prints", "epoch_##"))
        self.assertEqual(status, 0, err)
        sizes = []
        for name in ("epoch_00", "epoch_10"):
            with open(self.path("prints", name, "report.json"), encoding="utf-8") as handle:
                outer = json.load(handle)["layers"][0]
            sizes.append(outer["bbox_mm"]["max"][0] - outer["bbox_mm"]["min"][0])
        self.assertAlmostEqual(sizes[0], 2000.0, delta=1.0)  # 2 m cube, in millimetres
        self.assertAlmostEqual(sizes[1], 2800.0, delta=1.0)


if __name__ == "__main__":
    unittest.main()

"""The command line as a render farm runs it: the zip installed on a worker node by Blender's own
``extension install-file`` command, then 4 processes at once with ``--threads 1``, each on its own
copy of the demo .blend (with an aging series added), each rendering its chunk of an epoch range
and exporting, plus one task with an epoch the artifact does not have. Every output must be
there and equal to the same render made here, the exit statuses right, the JSON progress parse.

No Blender >= 4.2 executable can be installed here, so each process is a fresh bpy module (the
only Blender of that age available) that calls the commands' handlers, as ``blender --command``
would: Blender's ``extension`` command (bl_pkg) and Strata's ``strata`` command."""

import glob
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import unittest
from array import array

import bpy

import helpers

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SIDE = 96  # pixels of the renders
WORKERS = 4
EPOCHS_PER_TASK = 2
STEP = 10  # epochs 0, 10, ..., 70 over the 4 tasks

# what `blender --command extension install-file -r user_default -e strata.zip` runs
INSTALL = """
import os, sys, importlib, bpy
bl_pkg = sys.modules.get("bl_pkg") or importlib.import_module("bl_pkg")
status = bl_pkg.cli_extension(["install-file", "--repo", "user_default", "--enable", sys.argv[1]])
sys.stdout.flush(), sys.stderr.flush()
os._exit(int(status or 0))  # not sys.exit: the bpy 4.2 module crashes while exiting (see tests/blender/runner.py)
"""

# what `blender --command strata ARGS` runs on a node where the extension is installed
COMMAND = """
import os, sys, bpy
import addon_utils  # on sys.path once bpy is imported
name = "bl_ext.user_default.strata"
if name not in sys.modules:  # the preferences enable it at start-up; make sure
    addon_utils.enable(name, default_set=False)
try:
    status = sys.modules[name].cli.run(sys.argv[1:])
except SystemExit as stop:
    status = stop.code
sys.stdout.flush(), sys.stderr.flush()
os._exit(int(status or 0))  # not sys.exit: the bpy 4.2 module crashes while exiting (see tests/blender/runner.py)
"""


def demo_module():
    spec = importlib.util.spec_from_file_location("strata_demo", os.path.join(ROOT, "scripts", "demo.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def demo_blend_with_aging(path):
    """The demo's scene (the painted vessel's layers, camera, print window), where the outer layer
    grows by 10 % from epoch 0 to epoch 100 (an encrustation), saved to ``path``."""
    from strata import aging, bridge

    scene = demo_module().build_sample_scene(bpy)
    outer = bridge.layer_objects(scene)[0]
    grown = outer.data.copy()
    centre = [sum(v.co[a] for v in outer.data.vertices) / len(outer.data.vertices) for a in range(3)]
    grown.vertices.foreach_set("co", [centre[a] + 1.1 * (v.co[a] - centre[a]) for v in outer.data.vertices
                                      for a in range(3)])
    aging.attach(outer, [0.0, 100.0], [None, grown], {}, None, scene)
    bpy.ops.wm.save_as_mainfile(filepath=path)


def pixels_of(path):
    image = bpy.data.images.load(path, check_existing=False)
    try:
        values = array("f", [0.0]) * (image.size[0] * image.size[1] * 4)
        image.pixels.foreach_get(values)
        return tuple(image.size), values
    finally:
        bpy.data.images.remove(image)


@unittest.skipUnless(hasattr(bpy.utils, "register_cli_command"), "commands need Blender 4.2 or later")
class RenderFarmTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.folder = helpers.temp_dir("farm")
        cls.blend = os.path.join(cls.folder, "demo.blend")
        demo_blend_with_aging(cls.blend)
        found = glob.glob(os.path.join(helpers.build_dir(), "strata-*.zip"))
        if len(found) != 1:
            raise unittest.SkipTest(f"one staged zip expected, found {found}")
        node = os.path.join(cls.folder, "node")  # the worker node's own Blender user folders
        cls.env = dict(os.environ, BLENDER_USER_CONFIG=os.path.join(node, "config"),
                       BLENDER_USER_SCRIPTS=os.path.join(node, "scripts"),
                       BLENDER_USER_RESOURCES=os.path.join(node, "resources"),
                       BLENDER_USER_EXTENSIONS=os.path.join(node, "extensions"))
        done = subprocess.run([sys.executable, "-c", INSTALL, os.path.abspath(found[0])], env=cls.env,
                              capture_output=True, text=True, timeout=300)
        cls.install = (done.returncode, done.stdout + done.stderr)

    def tearDown(self):
        helpers.reset_scene()

    def start(self, *argv):
        return subprocess.Popen([sys.executable, "-c", COMMAND] + [str(a) for a in argv], env=self.env,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    def finish(self, processes):
        results = []
        for process in processes:
            out, err = process.communicate(timeout=600)
            results.append((process.returncode, out, err))
        return results

    def events(self, err):
        """The JSON objects of a process's stderr (Blender itself may print other lines there)."""
        return [json.loads(line) for line in err.splitlines() if line.startswith("{")]

    def test_four_processes_render_and_export_their_chunks_of_an_epoch_range(self):
        self.assertEqual(self.install[0], 0, self.install[1][-2000:])
        copies = []
        for worker in range(WORKERS):
            copy = os.path.join(self.folder, f"worker{worker}", "demo.blend")
            os.makedirs(os.path.dirname(copy))
            shutil.copyfile(self.blend, copy)
            copies.append(copy)
        renders = os.path.join(self.folder, "renders", "epoch_###.png")
        chunks = [(w * EPOCHS_PER_TASK * STEP, (w * EPOCHS_PER_TASK + EPOCHS_PER_TASK - 1) * STEP)
                  for w in range(WORKERS)]

        # the render tasks, all at once, plus a task asking for an epoch the artifact lacks
        tasks = [self.start("render", copy, "--epoch", f"{first}..{last}", "--epoch-step", STEP, "--threads", 1,
                            "--progress", "json", "--output", renders, "--width", SIDE, "--height", SIDE)
                 for copy, (first, last) in zip(copies, chunks)]
        tasks.append(self.start("render", copies[0], "--epoch", "90..110", "--epoch-step", STEP, "--threads", 1,
                                "--progress", "json", "--output", renders, "--width", SIDE, "--height", SIDE))
        results = self.finish(tasks)
        for status, out, err in results[:WORKERS]:
            self.assertEqual(status, 0, (out + err)[-3000:])
            events = self.events(err)
            self.assertEqual([e["event"] for e in events], ["start"] + ["output"] * EPOCHS_PER_TASK + ["end"])
            self.assertEqual(events[0]["threads"], 1)
            self.assertEqual(events[-1]["status"], 0)
        status, _out, err = results[WORKERS]
        self.assertEqual(status, 1)
        error = self.events(err)[-1]
        self.assertEqual(error["event"], "error")
        self.assertIn("outside the artifact's epochs (0 to 100)", error["message"])

        epochs = [first + k * STEP for first, _ in chunks for k in range(EPOCHS_PER_TASK)]
        names = sorted(os.listdir(os.path.dirname(renders)))
        self.assertEqual(names, [f"epoch_{e:03d}.png" for e in epochs])  # nothing from the failed task

        # each image is what Render Layer View gives at that epoch here, and the layer grows
        bpy.ops.wm.open_mainfile(filepath=self.blend)
        scene = bpy.context.scene
        covered = []
        for epoch in epochs:
            scene.strata.epoch = epoch
            reference = os.path.join(self.folder, "reference.png")
            bpy.ops.strata.render_layer_view(filepath=reference, width=SIDE, height=SIDE, threads=1)
            size, expected = pixels_of(reference)
            size_out, got = pixels_of(os.path.join(os.path.dirname(renders), f"epoch_{epoch:03d}.png"))
            self.assertEqual(size_out, (SIDE, SIDE))
            worst = max(abs(a - b) for a, b in zip(expected, got))
            self.assertLessEqual(worst, 1.5 / 255, f"epoch {epoch}")
            covered.append(sum(1 for a in got[3::4] if a > 0.5))
        self.assertEqual(covered, sorted(covered), "the outer layer grows with the epoch")
        self.assertLess(covered[0], covered[-1])

        # the export tasks: each exports the first epoch of its chunk into its own folder
        prints = os.path.join(self.folder, "prints", "epoch_###")
        results = self.finish([self.start("export", copy, "--epoch", first, "--threads", 1, "--progress", "json",
                                          "--directory", prints) for copy, (first, _last) in zip(copies, chunks)])
        widths = []
        for (status, out, err), (first, _last) in zip(results, chunks):
            self.assertEqual(status, 0, (out + err)[-3000:])
            self.assertEqual([e["event"] for e in self.events(err)], ["start", "output", "end"])
            folder = prints.replace("###", f"{first:03d}")
            with open(os.path.join(folder, "report.json"), encoding="utf-8") as handle:
                report = json.load(handle)
            for name in report["files"]:
                self.assertTrue(os.path.isfile(os.path.join(folder, name)), name)
            self.assertTrue(report["watertight"])
            outer = report["layers"][0]["bbox_mm"]
            widths.append(outer["max"][0] - outer["min"][0])
        self.assertEqual(widths, sorted(widths))
        self.assertAlmostEqual(widths[-1] / widths[0], 1.0 + 0.1 * chunks[-1][0] / 100.0, delta=0.01)
        leftovers = [p for p in glob.glob(os.path.join(self.folder, "**", "*partial*"), recursive=True)]
        self.assertEqual(leftovers, [])


# Flamenco's job compiler API, as far as the job type uses it: the tasks and commands it authors
FLAMENCO_STUB = """
const fs = require("fs"), vm = require("vm");
const tasks = [];
const author = {
  Task: (name, type) => { const t = {name, type, commands: []}; t.addCommand = (c) => t.commands.push(c); return t; },
  Command: (type, parameters) => ({type, parameters}),
};
const job = {settings: JSON.parse(process.argv[2]), addTask: (t) => tasks.push(t)};
vm.runInNewContext(fs.readFileSync(process.argv[1], "utf8") + "\\ncompileJob(job);", {author, job, Math});
console.log(JSON.stringify(tasks));
"""


@unittest.skipUnless(shutil.which("node"), "Node.js runs the Flamenco job type's JavaScript")
class FlamencoJobTypeTest(unittest.TestCase):
    def compile(self, settings):
        done = subprocess.run(["node", "-e", FLAMENCO_STUB, os.path.join(ROOT, "docs", "farm", "strata-render.js"),
                               json.dumps(settings)], capture_output=True, text=True, timeout=60)
        self.assertEqual(done.returncode, 0, done.stderr)
        return json.loads(done.stdout)

    def test_the_job_type_splits_the_epochs_into_tasks_of_valid_strata_commands(self):
        from strata import cli

        settings = {"blendfile": "/shared/artifact.blend", "scene": "Scene", "camera": "", "epoch_first": 0,
                    "epoch_last": 95, "epoch_step": 5, "chunk_size": 4, "render_output": "/shared/r/e_###.png",
                    "width": 0, "height": 0, "export_folder": "/shared/p/e_###", "threads": 2,
                    "strata_zip": "/shared/strata.zip"}
        tasks = self.compile(settings)
        self.assertEqual(len(tasks), 5)  # 20 epochs, 4 a task
        epochs = []
        for task in tasks:
            install, render, export = task["commands"]
            self.assertEqual(install["parameters"]["args"][:4], ["--command", "extension", "install-file", "--repo"])
            for command in (render, export):
                self.assertEqual(command["type"], "exec")
                self.assertEqual(command["parameters"]["exe"], "{blender}")
                args = command["parameters"]["args"]
                self.assertEqual(args[:2], ["--command", "strata"])
                parsed = cli._parser().parse_args(args[2:])  # raises cli.UsageError when not valid
                self.assertEqual((parsed.threads, parsed.scene, parsed.progress), (2, "Scene", "json"))
            parsed = cli._parser().parse_args(render["parameters"]["args"][2:])
            epochs += cli.parse_range(parsed.epoch, "--epoch", whole=False, step=parsed.epoch_step)
        self.assertEqual(epochs, [float(e) for e in range(0, 100, 5)])  # each epoch once, in order


if __name__ == "__main__":
    unittest.main()

"""The aging browser: the Epoch slider interpolates same-topology epochs (shape keys driven by it),
switches variant meshes to the nearest epoch, cross-fades texture epochs, and a keyframed epoch
renders two different frames. Everything reads the epoch currently shown."""

import json
import os
import shutil
import tempfile
import unittest
from array import array

import bpy

import helpers
from strata import aging, bridge
from strata.pure import materials

HERE = os.path.dirname(os.path.abspath(__file__))
EXAMPLE = os.path.join(HERE, "..", "data", "manifest_example", "manifest.json")


def reset_scene():
    """helpers.reset_scene() plus metres as scene units (other tests may change the unit scale)."""
    scene = helpers.reset_scene()
    scene.unit_settings.scale_length = 1.0
    return scene


def set_epoch(value):
    """Move the slider as the user does: set the property and let Blender update (handlers run)."""
    bpy.context.scene.strata.epoch = value
    bpy.context.view_layer.update()


def evaluated_positions(name):
    depsgraph = bpy.context.evaluated_depsgraph_get()
    return array("f", bridge.mesh_arrays(bpy.data.objects[name], depsgraph, uvs=False, normals=False)["positions"])


def image_pixels(image):
    pixels = array("f", [0.0]) * (image.size[0] * image.size[1] * 4)
    image.pixels.foreach_get(pixels)
    return pixels


class AgingTest(unittest.TestCase):
    def setUp(self):
        reset_scene()
        scene = bpy.context.scene
        scene.animation_data_clear()
        self.assertEqual(bpy.ops.strata.import_artifact(filepath=EXAMPLE), {"FINISHED"})

    def test_slider_between_epochs_interpolates_vertex_positions_linearly(self):
        set_epoch(0.0)
        start = evaluated_positions("Paint")
        set_epoch(100.0)
        end = evaluated_positions("Paint")
        self.assertGreater(max(abs(a - b) for a, b in zip(start, end)), 1e-4, "the epochs differ")
        for t in (25.0, 50.0, 80.0):
            set_epoch(t)
            now = evaluated_positions("Paint")
            f = t / 100.0
            worst = max(abs(n - ((1 - f) * a + f * b)) for n, a, b in zip(now, start, end))
            self.assertLess(worst, 1e-7, f"epoch {t}")

    def test_slider_outside_the_epochs_holds_the_first_and_last_state(self):
        set_epoch(0.0)
        start = evaluated_positions("Paint")
        set_epoch(200.0)
        last = evaluated_positions("Paint")
        set_epoch(-500.0)
        self.assertEqual(evaluated_positions("Paint"), start)
        set_epoch(10_000.0)
        self.assertEqual(evaluated_positions("Paint"), last)

    def test_different_topology_epochs_switch_to_the_nearest_variant(self):
        coating = bpy.data.objects["Coating"]
        for t, vertices in ((0.0, 114), (70.0, 114), (80.0, 62), (150.0, 62), (900.0, 62), (-5.0, 114)):
            set_epoch(t)
            self.assertEqual(len(coating.data.vertices), vertices, f"epoch {t}")
            self.assertEqual(len(evaluated_positions("Coating")) // 3, vertices, f"epoch {t}, evaluated")
        self.assertEqual(coating.data.materials[0], coating.get("strata_epoch_base").materials[0])

    def test_texture_epochs_cross_fade_in_the_image_the_material_samples(self):
        material = bpy.data.objects["Paint"].material_slots[0].material
        blend = materials.material_maps(material)["base_color"]
        own = image_pixels(bpy.data.images["paint_color.png"])
        faded = image_pixels(bpy.data.images["paint_color_faded.png"])
        for t, f in ((0.0, 0.0), (100.0, 0.0), (150.0, 0.5), (175.0, 0.75), (200.0, 1.0)):
            set_epoch(t)
            shown = image_pixels(blend)
            worst = max(abs(s - ((1 - f) * a + f * b)) for s, a, b in zip(shown, own, faded))
            self.assertLessEqual(worst, 0.5 / 255 + 1e-6, f"epoch {t}")  # an 8-bit image like its sources

    def test_keyframed_epoch_gives_two_different_frames(self):
        scene = bpy.context.scene
        scene.strata.epoch = 0.0
        scene.strata.keyframe_insert("epoch", frame=1)
        scene.strata.epoch = 200.0
        scene.strata.keyframe_insert("epoch", frame=11)
        scene.frame_set(1)
        self.assertAlmostEqual(scene.strata.epoch, 0.0)
        first = (evaluated_positions("Paint"), len(bpy.data.objects["Coating"].data.vertices))
        blend = materials.material_maps(bpy.data.objects["Paint"].material_slots[0].material)["base_color"]
        first_pixels = image_pixels(blend)
        scene.frame_set(11)
        self.assertAlmostEqual(scene.strata.epoch, 200.0)
        second = (evaluated_positions("Paint"), len(bpy.data.objects["Coating"].data.vertices))
        self.assertNotEqual(first[0], second[0])
        self.assertEqual((first[1], second[1]), (114, 62))
        self.assertNotEqual(first_pixels, image_pixels(blend))

    def test_keyframed_epoch_renders_two_different_images(self):
        scene = bpy.context.scene
        scene.strata.epoch = 0.0
        scene.strata.keyframe_insert("epoch", frame=1)
        scene.strata.epoch = 200.0
        scene.strata.keyframe_insert("epoch", frame=2)
        camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
        scene.collection.objects.link(camera)
        camera.location = (0.0, -0.05, 0.0)
        camera.data.clip_start = 0.001
        camera.rotation_euler = (1.5708, 0.0, 0.0)
        scene.camera = camera
        light = bpy.data.objects.new("Light", bpy.data.lights.new("Light", "SUN"))
        scene.collection.objects.link(light)
        scene.render.engine = "CYCLES"
        scene.cycles.samples = 1
        scene.cycles.device = "CPU"
        scene.cycles.use_denoising = False  # Debian's Blender is built without OpenImageDenoise
        scene.render.resolution_x = scene.render.resolution_y = 32
        scene.render.resolution_percentage = 100
        scene.render.image_settings.file_format = "PNG"
        folder = tempfile.mkdtemp(prefix="strata_aging_")
        images = []
        for frame in (1, 2):
            scene.frame_set(frame)
            scene.render.filepath = os.path.join(folder, f"frame{frame}.png")
            bpy.ops.render.render(write_still=True)
            images.append(image_pixels(bpy.data.images.load(scene.render.filepath)))
        difference = max(abs(a - b) for a, b in zip(*images))
        self.assertGreater(difference, 0.05, "the aged paint looks different in the second frame")

    def test_shown_mesh_is_what_the_bridge_gathers_for_the_layer_view_and_export(self):
        set_epoch(150.0)
        coating = bpy.data.objects["Coating"]
        self.assertEqual(aging.shown_mesh(coating, 150.0), coating.data)
        self.assertEqual(len(evaluated_positions("Coating")) // 3, len(coating.data.vertices))

    def test_aging_panel_lists_each_aged_layer_with_the_nearest_epoch_marked(self):
        from test_validate import FakeLayout

        set_epoch(90.0)
        panel = type("Panel", (), {"layout": FakeLayout()})()
        self.assertTrue(aging.STRATA_PT_aging.poll(bpy.context))
        aging.STRATA_PT_aging.draw(panel, bpy.context)
        lines = panel.layout.lines
        self.assertIn(("PROP", "epoch"), lines)
        self.assertIn(("TIME", "Epochs count in: year"), lines)
        self.assertIn(("NONE", "0, [100], 200"), lines)
        self.assertIn(("NONE", "0, [150]"), lines)


class AgingExportTest(unittest.TestCase):
    def test_print_export_writes_the_epoch_currently_shown(self):
        reset_scene()
        folder = os.path.join(tempfile.mkdtemp(prefix="strata_aging_export_"), "artifact")
        shutil.copytree(os.path.dirname(EXAMPLE), folder)
        with open(EXAMPLE, encoding="utf-8") as handle:
            data = json.load(handle)
        data["layers"] = data["layers"][:1]  # the paint: shape-key and texture epochs
        path = os.path.join(folder, "manifest.json")
        with open(path, "w", encoding="utf-8") as handle:
            json.dump(data, handle)
        self.assertEqual(bpy.ops.strata.import_artifact(filepath=path), {"FINISHED"})
        written = {}
        for epoch in (0.0, 200.0):
            set_epoch(epoch)
            out = tempfile.mkdtemp(prefix="strata_aging_print_")
            self.assertEqual(bpy.ops.strata.export_print(directory=out), {"FINISHED"})
            with open(os.path.join(out, "layer0_Paint.stl"), "rb") as handle:
                stl = handle.read()
            written[epoch] = (stl, image_pixels(bpy.data.images.load(os.path.join(out, "layer0_Paint.png"))))
        self.assertNotEqual(written[0.0][0], written[200.0][0], "the eroded geometry is exported at epoch 200")
        faded = image_pixels(bpy.data.images["paint_color_faded.png"])
        own = image_pixels(bpy.data.images["paint_color.png"])
        self.assertLessEqual(max(abs(a - b) for a, b in zip(written[200.0][1], faded)), 1.5 / 255)
        self.assertLessEqual(max(abs(a - b) for a, b in zip(written[0.0][1], own)), 1.5 / 255)


if __name__ == "__main__":
    unittest.main()

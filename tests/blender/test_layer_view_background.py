"""The layer view's module in background mode (Blender 3.4 --background and the bpy 4.5
module): it registers, its operator refuses to run without a window, nothing touches the GPU,
and a file saved while the view was on gets its objects back when it is loaded."""

import unittest

import bpy

import helpers
from strata import gather, viewport


class LayerViewBackgroundTest(unittest.TestCase):
    def test_the_toggle_cannot_run_in_background_and_no_draw_handler_is_added(self):
        self.assertTrue(hasattr(bpy.types, "STRATA_OT_layer_view_toggle"))
        self.assertFalse(bpy.ops.strata.layer_view_toggle.poll())
        with self.assertRaises(RuntimeError):
            bpy.ops.strata.layer_view_toggle()
        self.assertFalse(viewport.handler_installed())
        self.assertIsNone(viewport.renderer(), "no GPU resources in background mode")

    def test_loading_a_file_saved_with_the_view_on_restores_each_objects_own_state(self):
        helpers.reset_scene()
        shown = helpers.add_cube("Shown Layer", layer_index=0)
        hidden = helpers.add_cube("Hidden Layer", size=1.0, layer_index=1)
        # what the view leaves in a file saved while it was on: both hidden, the user's state saved
        for obj, user_hidden in ((shown, False), (hidden, True)):
            obj.strata.view_saved_hide = user_hidden
            obj.strata.view_hidden = True
            obj.hide_set(True)
        viewport._on_load_post(None)
        self.assertFalse(shown.hide_get())
        self.assertTrue(hidden.hide_get(), "the layer the user had hidden stays hidden")
        self.assertFalse(shown.strata.view_hidden or hidden.strata.view_hidden)

    def test_the_live_view_reads_the_layers_through_the_gatherer_with_every_tint(self):
        helpers.reset_scene()
        outer = helpers.add_cube("Outer", size=2.0, layer_index=0)
        inner = helpers.add_cube("Inner", size=1.0, layer_index=1)
        inner.strata.highlight = True
        inner.strata.tint_strength = 0.5
        depsgraph = bpy.context.evaluated_depsgraph_get()
        layers, notes = gather.render_layers(bpy.context.scene, depsgraph, [outer, inner], lenient=True)
        self.assertEqual(notes, [])
        self.assertEqual([layer["name"] for layer in layers], ["Outer", "Inner"])
        self.assertEqual([layer["highlight"] for layer in layers], [False, True])
        self.assertEqual([layer["tint_strength"] for layer in layers], [0.0, 0.5], "the render's inputs exactly")
        self.assertEqual(len(layers[0]["mesh"]["tri_vertices"]), 12 * 3)

    def test_the_live_view_draws_a_layer_without_its_missing_image_and_says_which(self):
        helpers.reset_scene()
        outer = helpers.add_cube("Outer", size=2.0, layer_index=0)
        image = helpers.missing_image_on(outer)
        depsgraph = bpy.context.evaluated_depsgraph_get()
        layers, notes = gather.render_layers(bpy.context.scene, depsgraph, [outer], lenient=True)
        self.assertNotIn("base_color", layers[0]["materials"][0], "drawn without the map")
        self.assertEqual(len(notes), 1)
        self.assertIn("layer 'Outer'", notes[0])
        self.assertIn(f"image '{image.name}' has no pixels", notes[0])
        with self.assertRaises(gather.GatherError) as refused:  # what a render or an export is told
            gather.render_layers(bpy.context.scene, depsgraph, [outer])
        self.assertIn(f"layer 'Outer': image '{image.name}' has no pixels", str(refused.exception))


if __name__ == "__main__":
    unittest.main()

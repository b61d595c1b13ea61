"""The README's first session from a script, as a newcomer meets it: the sample takes the
untouched default Cube's place and is the selection, Make Layers next gives exactly its three
layers, the layer list picks its layer, a greyed-out operator says why (the same sentence a
script gets), and Preview Print's second call gives everything back."""

import os
import shutil
import unittest

import bpy

import helpers


def default_cube():
    """The startup file's Cube, as factory settings make it."""
    helpers.reset_scene()
    bpy.ops.mesh.primitive_cube_add(size=2.0)
    cube = bpy.context.active_object
    cube.name = "Cube"
    return cube


class FirstSessionTest(unittest.TestCase):
    def test_the_sample_replaces_the_untouched_default_cube_and_make_layers_takes_exactly_it(self):
        default_cube()
        self.assertEqual(bpy.ops.strata.add_sample_artifact(kind="VESSEL"), {"FINISHED"})
        scene = bpy.context.scene
        self.assertNotIn("Cube", scene.objects, "the 2 m Cube would hide the 0.7 m vessel")
        selected = sorted(o.name for o in bpy.context.view_layer.objects.selected)
        self.assertEqual(selected, ["Clay Core", "Coating", "Painted Surface"])
        self.assertEqual(bpy.context.view_layer.objects.active.name, "Painted Surface")
        self.assertTrue(bpy.ops.strata.make_layers.poll(), "Make Layers is available right after")
        self.assertEqual(bpy.ops.strata.make_layers(), {"FINISHED"})
        layers = [o.name for o in scene.objects if o.strata.is_layer]
        self.assertEqual(sorted(layers), ["Clay Core", "Coating", "Painted Surface"])

    def test_a_cube_the_user_changed_is_kept(self):
        cube = default_cube()
        cube.location.x = 3.0
        bpy.ops.strata.add_sample_artifact(kind="VESSEL")
        self.assertIn("Cube", bpy.context.scene.objects)
        self.assertFalse(cube.select_get(), "only the sample is selected")

    def test_picking_a_row_of_the_list_makes_its_layer_the_active_and_selected_object(self):
        helpers.reset_scene()
        bpy.ops.strata.add_sample_artifact(kind="VESSEL")
        scene = bpy.context.scene
        core = scene.objects["Clay Core"]
        scene.strata.active_layer_index = scene.objects.find("Clay Core")
        self.assertEqual(bpy.context.view_layer.objects.active, core)
        self.assertEqual(list(bpy.context.view_layer.objects.selected), [core])
        # the settings box shows the picked layer
        from strata import ui

        self.assertEqual(ui.listed_layer(bpy.context), core)

    def test_the_lists_star_is_one_undo_step_named_highlight_layer(self):
        helpers.reset_scene()
        bpy.ops.strata.add_sample_artifact(kind="VESSEL")
        bpy.ops.strata.make_layers()
        coating = bpy.context.scene.objects["Coating"]
        star = bpy.ops.strata.highlight_layer
        # the undo history names an operator's step after its label (a property button's after
        # its tooltip sentence), and UNDO makes it a step of its own
        self.assertEqual(star.get_rna_type().name, "Highlight Layer")
        self.assertIn("UNDO", bpy.types.STRATA_OT_highlight_layer.bl_options)
        self.assertEqual(star(layer="Coating"), {"FINISHED"})
        self.assertTrue(coating.strata.highlight)
        self.assertFalse(bpy.context.scene.objects["Clay Core"].strata.highlight, "only the starred row")
        self.assertEqual(star(layer="Coating"), {"FINISHED"})
        self.assertFalse(coating.strata.highlight, "a second click unstars it")
        bpy.ops.mesh.primitive_cube_add()
        with self.assertRaisesRegex(RuntimeError, "'Cube' is not a layer of this scene"):
            star(layer="Cube")
        self.assertFalse(bpy.context.scene.objects["Cube"].strata.highlight)

    def test_a_greyed_out_operator_says_why_and_a_script_gets_the_same_sentence(self):
        from strata import operators, registration

        helpers.reset_scene()
        for operator, message in ((bpy.ops.strata.make_layers, operators.NO_MESH_SELECTED),
                                  (bpy.ops.strata.validate_layers, registration.NO_LAYERS),
                                  (bpy.ops.strata.move_layer, operators.NO_ACTIVE_LAYER)):
            with self.assertRaises(RuntimeError) as caught:
                operator()
            self.assertIn(message, str(caught.exception))
            self.assertNotIn("context is incorrect", str(caught.exception))

    def test_import_rti_refuses_before_its_file_browser_without_a_layer(self):
        from strata import rti

        helpers.reset_scene()
        self.assertFalse(bpy.ops.strata.import_rti.poll())
        with self.assertRaises(RuntimeError) as caught:
            bpy.ops.strata.import_rti("INVOKE_DEFAULT")
        self.assertIn(rti.NO_LAYER_FOR_RTI, str(caught.exception))

    def test_preview_print_hides_the_sources_and_a_second_call_gives_them_back(self):
        helpers.reset_scene()
        outer = helpers.add_cube("Outer", size=2.0, layer_index=0)
        inner = helpers.add_cube("Inner", size=1.0, layer_index=1)
        helpers.select_only([outer])
        bpy.ops.strata.add_window()
        window = bpy.context.active_object
        folder = helpers.temp_dir("first_session")
        self.addCleanup(shutil.rmtree, folder, True)
        self.assertEqual(bpy.ops.strata.export_print(directory=folder), {"FINISHED"})
        self.assertTrue(os.path.isfile(os.path.join(folder, "artifact.obj")))
        self.assertEqual(bpy.ops.strata.preview_print(directory=folder), {"FINISHED"})
        from strata import export

        self.assertTrue(export.preview_is_on(bpy.context.scene))
        self.assertEqual([o.hide_get() for o in (outer, inner, window)], [True, True, True], "sources hidden")
        self.assertEqual(bpy.ops.strata.preview_print(directory=folder), {"FINISHED"})
        self.assertFalse(export.preview_is_on(bpy.context.scene))
        self.assertFalse(any(c.name.startswith("Print Preview") for c in bpy.data.collections))
        self.assertEqual([o.hide_get() for o in (outer, inner, window)], [False, False, False], "given back")

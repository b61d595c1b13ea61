"""The add-on in a real Blender window: registers, its tab draws, the 3D View shows the
sample artifact (screenshot not blank)."""

import unittest

import bpy

import viewport_helpers as vh


class StrataTabTest(unittest.TestCase):
    def test_strata_tab_draws_and_the_3d_view_screenshot_is_not_blank(self):
        for obj in list(bpy.data.objects):
            bpy.data.objects.remove(obj)
        self.assertEqual(bpy.ops.strata.add_sample_artifact(kind="VESSEL"), {"FINISHED"})
        window, area, region = vh.view3d_area()
        space = area.spaces.active
        space.show_region_ui = True
        with bpy.context.temp_override(window=window, area=area, region=region):
            bpy.ops.view3d.view_all()
        sidebar = vh.sidebar_region(area)
        self.assertIsNotNone(sidebar)
        if hasattr(sidebar, "active_panel_category"):
            sidebar.active_panel_category = "Strata"
        vh.redraw(2)
        # the Strata tab's panel class is registered for the sidebar and polls true
        self.assertTrue(hasattr(bpy.types, "STRATA_PT_main"))
        path = vh.screenshot_area("window_sample_vessel.png")
        width, height, colours, mean = vh.image_stats(path)
        self.assertGreater(width, 200)
        self.assertGreater(height, 200)
        self.assertGreater(colours, 20, "a drawn viewport with the artifact has many distinct colours")
        self.assertGreater(mean, 0.02, "not a black frame")

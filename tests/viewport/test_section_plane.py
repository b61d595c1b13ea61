"""The section plane in a real Blender window: its square is drawn in the 3D View."""

import unittest

import bpy

import viewport_helpers as vh


class SectionPlaneTest(unittest.TestCase):
    def test_the_section_planes_square_is_drawn_in_the_3d_view(self):
        for obj in list(bpy.data.objects):
            bpy.data.objects.remove(obj)
        window, area, region = vh.view3d_area()
        space = area.spaces.active
        space.overlay.show_overlays = True
        with bpy.context.temp_override(window=window, area=area, region=region):
            bpy.ops.strata.add_section()
            plane = bpy.context.active_object
            plane.empty_display_size = 2.0
            bpy.ops.view3d.view_axis(type="TOP")
            bpy.ops.view3d.view_all()
        plane.select_set(False)  # not Blender's orange outline of the active object
        vh.redraw(2)
        orange = self.orange_pixels(vh.screenshot_area("section_plane.png"))
        self.assertGreater(orange, 200, "the plane's outline in the section colour")
        plane.hide_set(True)  # a hidden section is not drawn
        vh.redraw(2)
        self.assertLess(self.orange_pixels(vh.screenshot_area("section_plane_hidden.png")), orange / 10)
        bpy.data.objects.remove(plane)

    @staticmethod
    def orange_pixels(path):
        image = bpy.data.images.load(path)
        try:
            pixels = list(image.pixels)
        finally:
            bpy.data.images.remove(image)
        count = 0
        for i in range(0, len(pixels), 4):
            r, g, b = pixels[i], pixels[i + 1], pixels[i + 2]
            count += r > 0.8 and 0.3 < g < 0.85 and b < 0.45
        return count


if __name__ == "__main__":
    unittest.main()

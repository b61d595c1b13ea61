"""The RTI Drag Light widget's overlay in a real window: the hemisphere, the light dot and the
readout draw with the gpu module without an error (the modal loop itself needs real events)."""

import sys
import unittest

import bpy

import viewport_helpers as vh


class _Operator:
    """What the draw handler reads from the running Drag Light operator."""

    def __init__(self, region, settings):
        self.region_pointer = region.as_pointer()
        self._settings = settings

    def settings(self):
        return self._settings


class DragLightWidgetTest(unittest.TestCase):
    def test_hemisphere_overlay_draws_in_the_3d_view(self):
        rti = sys.modules["strata.rti"]
        for obj in list(bpy.data.objects):
            bpy.data.objects.remove(obj)
        bpy.ops.mesh.primitive_plane_add(size=2.0)
        settings = bpy.context.active_object.strata_rti
        _window, _area, region = vh.view3d_area()
        errors, calls = [], []

        def draw():
            if bpy.context.region is None or bpy.context.region.as_pointer() != region.as_pointer():
                return
            try:
                rti._draw_widget(_Operator(region, settings))
                calls.append(1)
            except Exception as error:  # recorded: a draw handler's exception is only printed
                errors.append(f"{type(error).__name__}: {error}")

        handle = bpy.types.SpaceView3D.draw_handler_add(draw, (), "WINDOW", "POST_PIXEL")
        try:
            vh.redraw(2)
        finally:
            bpy.types.SpaceView3D.draw_handler_remove(handle, "WINDOW")
        self.assertEqual(errors, [])
        self.assertGreater(len(calls), 0, "the 3D View drew the widget")
        self.assertTrue(hasattr(bpy.types, "STRATA_OT_rti_drag_light"))

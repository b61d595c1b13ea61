"""The live layer view in a real 3D View (Blender 3.4 under Xvfb, Mesa llvmpipe): it draws,
its settings take effect on the next redraw, Blender's own drawing of the layers is left out of
that 3D View only (local view) and given back, and toggling, resizing, editing, undo, deleting and unregistering leave no
errors and no handlers behind."""

import os
import sys
import tempfile
import unittest

import bpy

import viewport_helpers as vh


def strata_module(name):
    return sys.modules[f"strata.{name}"]


def composite_stats(viewport, space):
    """(covered pixel count, mean sRGB value of the covered pixels) of the space's last composite."""
    flat, width, height = viewport.renderer().read_composite(space.as_pointer())
    alpha = flat[3::4]
    covered = [i for i, a in enumerate(alpha) if a > 0.0]
    if not covered:
        return 0, 0.0
    mean = sum(flat[i * 4] + flat[i * 4 + 1] + flat[i * 4 + 2] for i in covered) / (3 * len(covered))
    return len(covered), mean


def composite_pixels(viewport, space):
    flat, _w, _h = viewport.renderer().read_composite(space.as_pointer())
    return list(flat)


class LayerViewTest(unittest.TestCase):
    """One vessel scene, the layer view switched on in the main 3D View."""

    @classmethod
    def setUpClass(cls):
        for obj in list(bpy.data.objects):
            bpy.data.objects.remove(obj)
        assert bpy.ops.strata.add_sample_artifact(kind="VESSEL") == {"FINISHED"}
        cls.window, cls.area, cls.region = vh.view3d_area()
        cls.space = cls.area.spaces.active
        with bpy.context.temp_override(window=cls.window, area=cls.area, region=cls.region):
            bpy.ops.view3d.view_all()

    def setUp(self):
        self.viewport = strata_module("viewport")
        self.layers = strata_module("bridge").layer_objects(bpy.context.scene)
        self.assertEqual(len(self.layers), 3)
        settings = bpy.context.scene.strata
        settings.view_mode, settings.shading, settings.v_alpha = "LAYERS", "PBR", 0.5
        for obj in self.layers:
            obj.strata.highlight = False

    def tearDown(self):
        if self.viewport.is_enabled(self.space):
            self.toggle()
        self.assertIsNone(self.viewport.error_message())

    def toggle(self):
        with bpy.context.temp_override(window=self.window, area=self.area, region=self.region):
            self.assertEqual(bpy.ops.strata.layer_view_toggle(), {"FINISHED"})
        vh.redraw(1)

    def test_layer_view_draws_the_vessel_and_the_screenshot_is_not_blank(self):
        self.toggle()
        self.assertTrue(self.viewport.is_enabled(self.space))
        self.assertTrue(self.viewport.handler_installed())
        covered, mean = composite_stats(self.viewport, self.space)
        self.assertGreater(covered, 0.05 * self.region.width * self.region.height, "the vessel covers the view")
        self.assertGreater(mean, 0.2)
        self.assertGreater(self.viewport.frame_time_ms(self.space), 0.0)
        path = vh.screenshot_area("layer_view_vessel.png")
        _w, _h, colours, brightness = vh.image_stats(path)
        self.assertGreater(colours, 20)
        self.assertGreater(brightness, 0.05)

    def test_panel_rows_show_the_toggle_and_the_frame_time(self):
        class Layout:  # records what the panel asks Blender's UILayout to draw
            def __init__(self):
                self.items = []

            def operator(self, idname, **kw):
                self.items.append(("operator", idname, kw.get("depress")))

            def label(self, text="", **_kw):
                self.items.append(("label", text))

            def box(self):
                return self

        def rows():
            layout = Layout()
            with bpy.context.temp_override(window=self.window, area=self.area, region=self.region):
                self.viewport.draw_panel(layout, bpy.context)
            return layout.items

        self.assertEqual(rows(), [("operator", "strata.layer_view_toggle", False)])
        self.toggle()
        items = rows()
        self.assertEqual(items[0], ("operator", "strata.layer_view_toggle", True))
        self.assertRegex(items[1][1], r"^Frame time: \d+\.\d ms$")

    def test_switching_on_leaves_the_users_visibility_alone_and_off_leaves_the_local_view(self):
        hidden_before = self.layers[1]
        hidden_before.hide_set(True)
        self.toggle()
        # Blender's own drawing of the layers is left out of this 3D View only (its local view)
        self.assertIsNotNone(self.space.local_view, "the layer view's 3D View is in local view")
        self.assertEqual([o.hide_get() for o in self.layers], [False, True, False], "the outliner's eyes as set")
        # the user's hidden layer is not drawn by the layer view either
        self.assertEqual([o.name for o in self.viewport.visible_layers(bpy.context.scene)],
                         [self.layers[0].name, self.layers[2].name])
        self.toggle()
        self.assertFalse(self.viewport.handler_installed(), "no handler left when the view is off")
        self.assertIsNone(self.space.local_view, "local view left again")
        self.assertEqual([o.hide_get() for o in self.layers], [False, True, False])
        hidden_before.hide_set(False)

    def test_settings_take_effect_on_the_next_redraw(self):
        self.toggle()
        base = composite_pixels(self.viewport, self.space)
        settings = bpy.context.scene.strata
        self.layers[2].strata.highlight = True
        settings.v_alpha = 1.0  # only the core: the outside looks different
        vh.redraw(1)
        core_only = composite_pixels(self.viewport, self.space)
        self.assertNotEqual(base, core_only)
        settings.v_alpha = 0.5
        self.layers[2].strata.highlight = False
        for shading in ("GEOMETRY", "NORMAL"):
            settings.shading = shading
            vh.redraw(1)
            self.assertNotEqual(composite_pixels(self.viewport, self.space), base, shading)
        settings.shading = "PBR"
        settings.view_mode = "ALPHA_BLEND"
        vh.redraw(1)
        self.assertNotEqual(composite_pixels(self.viewport, self.space), base, "alpha blend differs")
        settings.view_mode = "LAYERS"
        self.layers[0].strata.tint_strength = 1.0
        vh.redraw(1)
        self.assertNotEqual(composite_pixels(self.viewport, self.space), base, "tint")
        self.layers[0].strata.tint_strength = 0.0
        vh.redraw(1)
        self.assertEqual(composite_pixels(self.viewport, self.space), base, "back to the same image")

    def test_orbiting_the_view_uploads_no_geometry(self):
        self.toggle()
        stats = dict(self.viewport.renderer().stats)
        before = composite_pixels(self.viewport, self.space)
        r3d = self.space.region_3d
        rotation = r3d.view_rotation.copy()
        from mathutils import Quaternion

        r3d.view_rotation = Quaternion((0.0, 0.0, 1.0), 0.6) @ rotation
        vh.redraw(2)
        after = self.viewport.renderer().stats
        self.assertEqual(after["batch_builds"], stats["batch_builds"])
        self.assertEqual(after["texture_uploads"], stats["texture_uploads"])
        self.assertGreater(after["frames"], stats["frames"])
        self.assertNotEqual(composite_pixels(self.viewport, self.space), before, "the view did turn")
        r3d.view_rotation = rotation

    def test_corners_share_vertices_so_the_geometry_takes_a_fraction_of_one_vertex_per_corner(self):
        self.toggle()
        renderer = self.viewport.renderer()
        gpu_view = strata_module("viewport.gpu_view")
        triangles = 0
        for obj in self.layers:
            layer = renderer.layers[gpu_view.object_key(obj)]
            triangles += layer.triangles
            if layer.tangents:  # a normal map: each triangle's flat tangent is its own
                self.assertLessEqual(layer.vertices, 3 * layer.triangles, obj.name)
            else:  # a vertex per distinct corner: never more than the mesh's own corners (loops), and
                # for the vessel's smooth surfaces about one per mesh vertex
                self.assertLessEqual(layer.vertices, len(obj.data.loops), obj.name)
                self.assertLess(layer.vertices, 1.1 * len(obj.data.vertices), obj.name)
        memory = renderer.gpu_memory()
        per_corner = triangles * 3 * gpu_view.VERTEX_BYTES
        # the two smooth layers take about a sixth of one vertex per corner, the normal-mapped one all
        self.assertLess(memory["geometry"], 0.6 * per_corner, memory)
        self.assertGreater(memory["textures"], 0)
        self.assertGreater(memory["targets"], self.region.width * self.region.height * 16 * 3)

    def test_editing_a_mesh_rebuilds_that_layer_only(self):
        self.toggle()
        builds = self.viewport.renderer().stats["batch_builds"]
        mesh = self.layers[0].data
        co = [0.0] * (len(mesh.vertices) * 3)
        mesh.vertices.foreach_get("co", co)
        mesh.vertices.foreach_set("co", [c * 1.05 for c in co])
        mesh.update()
        vh.redraw(1)
        self.assertEqual(self.viewport.renderer().stats["batch_builds"], builds + 1)
        mesh.vertices.foreach_set("co", co)
        mesh.update()
        vh.redraw(1)

    def test_a_highlight_or_tint_rebuilds_nothing_but_a_moved_vertex_or_object_rebuilds_its_layer(self):
        # Blender tags the object's geometry, transform and mesh for a change of its own
        # properties too: the layer is checked against what its batches were built from
        self.toggle()
        stats = self.viewport.renderer().stats
        builds, uploads = stats["batch_builds"], stats["texture_uploads"]
        before = composite_pixels(self.viewport, self.space)
        layer = self.layers[0]
        layer.strata.highlight = True
        vh.redraw(1)
        layer.strata.tint_strength = 0.8
        vh.redraw(1)
        self.assertEqual((stats["batch_builds"], stats["texture_uploads"]), (builds, uploads))
        self.assertNotEqual(composite_pixels(self.viewport, self.space), before, "the highlight and tint show")
        layer.strata.highlight, layer.strata.tint_strength = False, 0.0
        vh.redraw(1)
        self.assertEqual(composite_pixels(self.viewport, self.space), before)
        mesh = layer.data
        vertex = mesh.vertices[0].co.copy()
        mesh.vertices[0].co = vertex + vertex.__class__((0.02, 0.0, 0.03))
        mesh.update()
        vh.redraw(1)
        self.assertEqual(stats["batch_builds"], builds + 1, "a moved vertex rebuilds the layer")
        mesh.vertices[0].co = vertex
        mesh.update()
        x = layer.location.x
        layer.location.x = x + 0.05
        vh.redraw(1)
        self.assertEqual(stats["batch_builds"], builds + 2, "so does moving the object (the vertex back with it)")
        layer.location.x = x
        vh.redraw(1)
        self.assertEqual(composite_pixels(self.viewport, self.space), before)

    def test_resizing_the_area_resizes_the_targets_and_keeps_drawing(self):
        self.toggle()
        size = (self.region.width, self.region.height)
        with bpy.context.temp_override(window=self.window, area=self.area, region=self.region):
            self.assertEqual(bpy.ops.screen.screen_full_area(), {"FINISHED"})  # same space, bigger region
        try:
            window, area, region = vh.view3d_area()
            self.assertEqual(area.spaces.active.as_pointer(), self.space.as_pointer())
            self.assertNotEqual((region.width, region.height), size)
            vh.redraw(1)
            _flat, w, h = self.viewport.renderer().read_composite(self.space.as_pointer())
            self.assertEqual((w, h), (region.width, region.height))
            covered, _mean = composite_stats(self.viewport, self.space)
            self.assertGreater(covered, 0)
        finally:
            with bpy.context.temp_override(window=window, area=area, region=region):
                bpy.ops.screen.back_to_previous()
            self.__class__.window, self.__class__.area, self.__class__.region = vh.view3d_area()
        vh.redraw(1)
        _flat, w, h = self.viewport.renderer().read_composite(self.space.as_pointer())
        self.assertEqual((w, h), size, "back to the old size")

    def test_two_3d_views_draw_only_where_switched_on_and_the_other_shows_the_objects(self):
        other = next(a for a in self.window.screen.areas if a.type == "DOPESHEET_EDITOR")
        other.type = "VIEW_3D"
        try:
            other_space = other.spaces.active
            region = next(r for r in other.regions if r.type == "WINDOW")
            with bpy.context.temp_override(window=self.window, area=other, region=region):
                bpy.ops.view3d.view_all()
            vh.redraw(1)
            before = vh.area_pixels(other)
            self.toggle()
            self.assertFalse(self.viewport.is_enabled(other_space))
            self.assertIsNone(self.viewport.renderer().read_composite(other_space.as_pointer())[0])
            # the other 3D View, the outliner and renders still see every layer
            self.assertIsNone(other_space.local_view)
            self.assertEqual(vh.area_pixels(other), before, "the other 3D View draws the objects as before")
            self.assertTrue(all(o.visible_get() and not o.hide_get() and not o.hide_render for o in self.layers))
            with bpy.context.temp_override(window=self.window, area=other, region=region):
                self.assertEqual(bpy.ops.strata.layer_view_toggle(), {"FINISHED"})
            vh.redraw(1)
            self.assertIsNotNone(other_space.local_view)
            _flat, w, h = self.viewport.renderer().read_composite(other_space.as_pointer())
            self.assertEqual((w, h), (region.width, region.height))
            with bpy.context.temp_override(window=self.window, area=other, region=region):
                self.assertEqual(bpy.ops.strata.layer_view_toggle(), {"FINISHED"})
            self.assertIsNone(other_space.local_view)
            self.assertTrue(self.viewport.handler_installed(), "the first view is still on")
            self.assertIsNotNone(self.space.local_view)
        finally:
            other.type = "DOPESHEET_EDITOR"

    def test_undo_keeps_the_view_drawing_and_the_layers_out_of_its_local_view(self):
        self.toggle()
        bpy.ops.ed.undo_push(message="before move")
        self.layers[0].location.x += 0.5
        bpy.ops.ed.undo_push(message="moved")
        vh.redraw(1)
        with bpy.context.temp_override(window=self.window, area=self.area, region=self.region):
            bpy.ops.ed.undo()
        vh.redraw(2)
        self.layers = strata_module("bridge").layer_objects(bpy.context.scene)  # undo replaces the objects
        self.assertEqual(self.layers[0].location.x, 0.0)
        self.assertIsNotNone(self.space.local_view)
        self.assertFalse(any(o.hide_get() for o in self.layers))
        covered, _mean = composite_stats(self.viewport, self.space)
        self.assertGreater(covered, 0)

    def test_a_shader_compile_error_shows_one_message_and_the_cpu_image(self):
        shaders = strata_module("viewport.shaders")
        original = shaders.read_source

        def broken(name):
            text = original(name)
            return text + "\n#error broken on purpose\n" if name == "strata_layer_frag.glsl" else text

        shaders.read_source = broken
        self.viewport.draw.gpu_renderer = None  # the next draw compiles again
        try:
            self.toggle()
            message = self.viewport.error_message()
            self.assertIsNotNone(message)
            self.assertIn("layer shader did not compile", message)
            self.assertIsNone(self.viewport.fallback().error)
            self.assertGreater(self.viewport.fallback().frames, 0, "the CPU renderer's image is drawn instead")
            path = vh.screenshot_area("layer_view_fallback.png")
            _w, _h, colours, brightness = vh.image_stats(path)
            self.assertGreater(colours, 20)
            vh.redraw(1)  # and the viewport keeps drawing
        finally:
            shaders.read_source = original
            self.toggle()
            self.viewport.draw.gpu_renderer = None
            self.viewport.draw.gpu_error = None

    def test_z_deleting_a_layer_object_while_on_keeps_drawing(self):
        self.toggle()
        victim = self.layers[0]
        bpy.data.objects.remove(victim)
        vh.redraw(1)
        self.assertEqual(len(self.viewport.visible_layers(bpy.context.scene)), 2)
        covered, _mean = composite_stats(self.viewport, self.space)
        self.assertGreater(covered, 0, "the inner layers are drawn")
        self.toggle()
        self.assertIsNone(self.space.local_view)
        # rebuild the scene for the tests after this one
        self.__class__.setUpClass()


class LayerViewLifecycleTest(unittest.TestCase):
    """Unregistering while on, and saving/reloading mid-way."""

    def setUp(self):
        for obj in list(bpy.data.objects):
            bpy.data.objects.remove(obj)
        self.assertEqual(bpy.ops.strata.add_sample_artifact(kind="VESSEL"), {"FINISHED"})
        self.window, self.area, self.region = vh.view3d_area()

    def toggle(self):
        with bpy.context.temp_override(window=self.window, area=self.area, region=self.region):
            self.assertEqual(bpy.ops.strata.layer_view_toggle(), {"FINISHED"})
        vh.redraw(1)

    def test_unregistering_while_on_removes_the_handler_and_restores_the_objects(self):
        import addon_utils

        self.toggle()
        viewport = strata_module("viewport")
        self.assertTrue(viewport.handler_installed())
        names = [o.name for o in bpy.data.objects if o.strata.is_layer]
        addon_utils.disable("strata", default_set=True)
        try:
            self.assertFalse(viewport.handler_installed())
            self.assertIsNone(self.area.spaces.active.local_view, "the 3D View shows every object again")
            self.assertFalse(any(bpy.data.objects[n].hide_get() for n in names))
            vh.redraw(1)  # the viewport still draws (no dangling callback)
        finally:
            self.assertIsNotNone(addon_utils.enable("strata", default_set=True))
        self.assertFalse(strata_module("viewport").handler_installed())

    def test_a_file_saved_with_the_view_on_shows_every_object_in_a_blender_without_strata(self):
        self.toggle()
        space = self.area.spaces.active
        path = os.path.join(tempfile.mkdtemp(prefix="strata_view_"), "mid_way.blend")
        bpy.ops.wm.save_as_mainfile(filepath=path, copy=True)
        # after saving, the view is still on and its 3D View still leaves the layers out
        self.assertTrue(strata_module("viewport").is_enabled(space))
        self.assertIsNotNone(space.local_view)
        self.toggle()
        import subprocess

        # a factory-startup Blender: no add-on, no handler can fix anything up
        raw = (
            "import bpy, sys; bpy.ops.wm.open_mainfile(filepath=sys.argv[-1]); "
            "meshes = [o for o in bpy.data.objects if o.type == 'MESH']; "
            "views = [a.spaces.active for s in bpy.data.screens for a in s.areas if a.type == 'VIEW_3D']; "
            "print('RAW', len(meshes), sum(o.hide_get() or o.hide_viewport or o.hide_render for o in meshes), "
            "sum(v.local_view is not None for v in views))"
        )
        result = subprocess.run([bpy.app.binary_path, "--background", "--factory-startup", "--python-expr", raw,
                                 "--", path], capture_output=True, text=True, timeout=300)
        line = next((l for l in result.stdout.splitlines() if l.startswith("RAW")), None)
        self.assertEqual(line, "RAW 3 0 0", "3 meshes, none hidden, no 3D View in local view\n" + result.stdout)

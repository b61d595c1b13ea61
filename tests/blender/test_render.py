"""strata.render_layer_view in Blender: known colours through the whole pipeline (bridge,
materials, camera matrices, native renderer, Blender image, PNG/EXR files)."""

import math
import os
import unittest
from array import array

import bpy

import helpers

SIZE = 32
TOLERANCE = 1.5 / 255.0  # the Blender image stores 8-bit values

# the shading model's light setup (native/include/strata/shading.hpp)
HEADLIGHT = 2.5
SKY = (0.30, 0.31, 0.34)


def face_on(base, roughness=0.5, metallic=0.0):
    """Linear colour of a flat material seen face-on (normal towards the viewer, up = +Z)."""
    a2 = (max(roughness, 0.045) ** 2) ** 2
    out = []
    for c, sky in zip(base, SKY):
        f0 = 0.04 * (1 - metallic) + c * metallic
        albedo = c * (1 - metallic)
        direct = ((1 - f0) * albedo / math.pi + f0 / (math.pi * a2) * 0.25) * HEADLIGHT
        out.append(direct + sky * (albedo + f0))
    return out


def srgb(c):
    c = min(max(c, 0.0), 1.0)
    return c * 12.92 if c <= 0.0031308 else 1.055 * c ** (1 / 2.4) - 0.055


def mean(*colours):
    return [sum(v) / len(colours) for v in zip(*colours)]


def flat_material(name, colour):
    material = bpy.data.materials.new(name)
    material.use_nodes = True
    bsdf = next(n for n in material.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
    bsdf.inputs["Base Color"].default_value = (*colour, 1.0)
    bsdf.inputs["Roughness"].default_value = 0.5
    bsdf.inputs["Metallic"].default_value = 0.0
    return material


RED, BLUE = (0.8, 0.1, 0.1), (0.1, 0.2, 0.8)


class RenderLayerViewTest(unittest.TestCase):
    def setUp(self):
        self.scene = helpers.reset_scene()
        self.outer = helpers.add_cube("Outer", size=2.0, layer_index=0)
        self.inner = helpers.add_cube("Inner", size=1.0, layer_index=1)
        self.outer.data.materials.append(flat_material("Red", RED))
        self.inner.data.materials.append(flat_material("Blue", BLUE))
        # an orthographic camera above, looking down: the top faces are seen face-on
        helpers.top_camera(self.scene, 3.0)
        settings = self.scene.strata
        settings.view_mode, settings.shading, settings.v_alpha = "LAYERS", "GEOMETRY", 0.5
        for obj in (self.outer, self.inner):
            obj.strata.highlight = False
            obj.strata.tint_strength = 0.0

    def render(self, **options):
        result = bpy.ops.strata.render_layer_view(width=SIZE, height=SIZE, **options)
        self.assertEqual(result, {"FINISHED"})
        image = bpy.data.images["Strata Layer View"]
        self.assertEqual(tuple(image.size), (SIZE, SIZE))
        pixels = array("f", [0.0]) * (SIZE * SIZE * 4)
        image.pixels.foreach_get(pixels)
        return pixels

    def assertPixel(self, pixels, x, y, linear, alpha=1.0):
        p = pixels[(y * SIZE + x) * 4:(y * SIZE + x) * 4 + 4]
        self.assertAlmostEqual(p[3], alpha, delta=TOLERANCE, msg=f"alpha at {x}, {y}")
        if alpha == 0.0:
            return
        for channel in range(3):
            self.assertAlmostEqual(p[channel], srgb(linear[channel]), delta=TOLERANCE,
                                   msg=f"channel {channel} at {x}, {y}: {list(p)}")

    # pixel 16 sees both cubes (x = 0.05), pixel 7 only the outer one (x = -0.80), pixel 1 none
    def test_nested_cubes_average_their_colours_where_both_are_present(self):
        pixels = self.render()
        self.assertPixel(pixels, 16, 16, mean(face_on(RED), face_on(BLUE)))
        self.assertPixel(pixels, 7, 16, face_on(RED))
        self.assertPixel(pixels, 16, 25, face_on(RED))
        self.assertPixel(pixels, 1, 1, None, alpha=0.0)

    def test_roughness_read_through_separate_color_uses_that_channel_of_a_packed_image(self):
        # glTF packs occlusion, roughness, metallic into R, G, B of one image
        packed = bpy.data.images.new("ORM", 4, 4, float_buffer=True)
        packed.colorspace_settings.name = "Non-Color"
        packed.pixels.foreach_set(array("f", [1.0, 0.5, 0.0, 1.0] * 16))
        tree = self.outer.data.materials[0].node_tree
        bsdf = next(n for n in tree.nodes if n.type == "BSDF_PRINCIPLED")
        texture = tree.nodes.new("ShaderNodeTexImage")
        texture.image = packed
        separate = tree.nodes.new("ShaderNodeSeparateColor")
        tree.links.new(texture.outputs["Color"], separate.inputs[0])
        tree.links.new(separate.outputs["Green"], bsdf.inputs["Roughness"])
        self.scene.strata.shading = "PBR"
        pixels = self.render()
        self.assertPixel(pixels, 7, 16, face_on(RED, roughness=0.5))  # not R's 1.0
        tree.links.new(separate.outputs["Red"], bsdf.inputs["Roughness"])
        self.assertPixel(self.render(), 7, 16, face_on(RED, roughness=1.0))

    def test_highlighting_the_inner_layer_with_v_alpha_1_shows_it_alone(self):
        self.inner.strata.highlight = True
        self.scene.strata.v_alpha = 1.0
        pixels = self.render()
        self.assertPixel(pixels, 16, 16, face_on(BLUE))
        self.assertPixel(pixels, 7, 16, None, alpha=0.0)  # only the outer layer there: uncovered

    def test_one_highlighted_layer_of_two_gets_v_alpha(self):
        self.inner.strata.highlight = True
        self.scene.strata.v_alpha = 0.75
        pixels = self.render()
        red, blue = face_on(RED), face_on(BLUE)
        self.assertPixel(pixels, 16, 16, [0.25 * r + 0.75 * b for r, b in zip(red, blue)])

    def test_a_hidden_layer_is_not_rendered(self):
        self.inner.hide_set(True)
        pixels = self.render()
        self.assertPixel(pixels, 16, 16, face_on(RED))

    def test_a_missing_image_refuses_the_render_naming_the_layer_and_the_image(self):
        image = helpers.missing_image_on(self.outer)
        with self.assertRaises(RuntimeError) as refused:
            bpy.ops.strata.render_layer_view(width=SIZE, height=SIZE)
        self.assertIn(f"layer 'Outer': image '{image.name}' has no pixels", str(refused.exception))

    def test_a_second_render_reuses_the_meshes_read_until_the_depsgraph_says_they_changed(self):
        from strata import render

        first = render.gather_layers(bpy.context, bpy.context.evaluated_depsgraph_get())
        again = render.gather_layers(bpy.context, bpy.context.evaluated_depsgraph_get())
        self.assertIs(again[1]["mesh"]["positions"], first[1]["mesh"]["positions"], "not read again")
        self.assertPixel(self.render(), 7, 16, face_on(RED))
        for vertex in self.inner.data.vertices:  # the inner cube grows to 1.8 (edited: a geometry update)
            vertex.co *= 1.8
        self.inner.data.update()
        self.assertPixel(self.render(), 7, 16, mean(face_on(RED), face_on(BLUE)))
        self.inner.location.x = 5.0  # moved away
        self.assertPixel(self.render(), 16, 16, face_on(RED))

    def test_both_methods_give_the_same_image(self):
        self.scene.strata.shading = "PBR"
        fast = self.render(method="PER_LAYER")
        reference = self.render(method="ABUFFER")
        self.assertEqual(list(fast), list(reference))

    def test_png_and_exr_files_hold_the_render(self):
        folder = helpers.temp_dir("render")
        png = os.path.join(folder, "view.png")
        exr = os.path.join(folder, "sub", "view.exr")
        self.render(filepath=png)
        self.render(filepath=exr)
        self.assertTrue(os.path.getsize(exr) > 0)
        loaded = bpy.data.images.load(png)
        pixels = array("f", [0.0]) * (SIZE * SIZE * 4)
        loaded.pixels.foreach_get(pixels)
        self.assertPixel(pixels, 16, 16, mean(face_on(RED), face_on(BLUE)))
        self.assertPixel(pixels, 1, 1, None, alpha=0.0)

    def test_alpha_blending_mode_draws_the_inner_layer_over_the_outer(self):
        self.scene.strata.view_mode = "ALPHA_BLEND"
        pixels = self.render()
        p = pixels[(16 * SIZE + 16) * 4:(16 * SIZE + 16) * 4 + 4]
        self.assertGreater(p[2], p[0])  # blue dominates although the red layer is in front
        self.assertAlmostEqual(p[3], 1 - 0.5 ** 4, delta=TOLERANCE)  # four fragments of opacity 1/2

    def test_no_camera_is_an_error_that_names_the_fix(self):
        self.scene.camera = None
        with self.assertRaises(RuntimeError) as caught:
            bpy.ops.strata.render_layer_view(width=SIZE, height=SIZE)
        self.assertIn("no active camera", str(caught.exception))

    def test_no_layers_is_an_error(self):
        for obj in (self.outer, self.inner):
            obj.strata.is_layer = False
        with self.assertRaises(RuntimeError) as caught:
            bpy.ops.strata.render_layer_view(width=SIZE, height=SIZE)
        self.assertIn("No visible layers", str(caught.exception))

    def test_a_bad_file_extension_is_refused(self):
        with self.assertRaises(RuntimeError) as caught:
            bpy.ops.strata.render_layer_view(width=SIZE, height=SIZE, filepath=os.path.join(helpers.temp_dir("r"), "x.jpg"))
        self.assertIn(".png or .exr", str(caught.exception))

    def test_a_folder_that_cannot_be_made_is_a_clear_error_not_a_traceback(self):
        blocker = os.path.join(helpers.temp_dir("r"), "a file")
        with open(blocker, "w") as f:
            f.write("in the way")
        with self.assertRaises(RuntimeError) as caught:
            bpy.ops.strata.render_layer_view(width=SIZE, height=SIZE, filepath=os.path.join(blocker, "sub", "x.png"))
        self.assertIn("cannot make the folder", str(caught.exception))
        self.assertNotIn("Traceback", str(caught.exception))
        self.assertIn("Strata Layer View", bpy.data.images)  # the render itself is kept

    def test_a_render_on_a_worker_thread_reports_progress_and_a_cancelled_one_raises(self):
        import threading

        from strata import _strata, render

        arguments = render.render_arguments(bpy.context, width=SIZE, height=SIZE)
        progress = _strata.Progress()
        done = {}
        worker = threading.Thread(target=lambda: done.update(result=_strata.render(**arguments, progress=progress)))
        worker.start()
        worker.join(60)
        self.assertEqual(progress.fraction, 1.0)
        self.assertEqual(len(done["result"]["pixels"]), SIZE * SIZE * 4)
        cancelled = _strata.Progress()
        cancelled.cancel()
        with self.assertRaises(_strata.Cancelled):
            _strata.render(**arguments, progress=cancelled)

    def test_diagnostics_count_the_fragments_of_the_nested_cubes(self):
        from strata import _strata, render

        result = _strata.render(**render.render_arguments(bpy.context, width=SIZE, height=SIZE, diagnostics=True))
        centre = 16 * SIZE + 16
        self.assertEqual(result["fragment_count"][centre], 4)  # two closed cubes: in and out of each
        self.assertEqual(result["front_layer"][centre], 0)
        self.assertEqual(result["front_layer"][1 * SIZE + 1], -1)

    def test_the_paper_figures_are_written_and_the_settings_restored(self):
        from strata import render

        folder = helpers.temp_dir("figures")
        self.scene.strata.shading = "NORMAL"
        paths = render.render_figures(bpy.context, folder, width=SIZE, height=SIZE)
        self.assertEqual(len(paths), len(render.FIGURES))
        for path in paths:
            self.assertTrue(os.path.getsize(path) > 0, path)
        self.assertEqual(self.scene.strata.shading, "NORMAL")
        self.assertFalse(self.inner.strata.highlight)


if __name__ == "__main__":
    unittest.main()


# the section view: nested spheres of radii 1.0, 0.8 and 0.6, tinted red, green and blue
SECTION_SIZE = 64
SECTION_SCALE = 2.5  # the orthographic camera sees [-1.25, 1.25] square
SECTION_TINTS = ((0.9, 0.1, 0.1), (0.1, 0.8, 0.2), (0.2, 0.3, 0.9))
SECTION_RADII = (1.0, 0.8, 0.6)


class SectionViewRenderTest(unittest.TestCase):
    """Render Layer View with Section View on shows the artifact sawn off at the section plane,
    each layer's band capped in its tint (docs/section.md)."""

    def setUp(self):
        self.scene = helpers.reset_scene()
        self.spheres = []
        for index, (radius, tint) in enumerate(zip(SECTION_RADII, SECTION_TINTS)):
            bpy.ops.mesh.primitive_uv_sphere_add(segments=128, ring_count=64, radius=radius)
            obj = bpy.context.active_object
            obj.name = f"Sphere {index}"
            obj.strata.is_layer, obj.strata.layer_index = True, index
            obj.strata.tint, obj.strata.tint_strength, obj.strata.highlight = tint, 0.0, False
            self.spheres.append(obj)
        helpers.top_camera(self.scene, SECTION_SCALE)
        settings = self.scene.strata
        settings.view_mode, settings.shading, settings.v_alpha = "LAYERS", "GEOMETRY", 0.5
        self.assertEqual(bpy.ops.strata.add_section(), {"FINISHED"})  # level, through the centre
        self.plane = bpy.context.active_object

    def render(self):
        self.assertEqual(bpy.ops.strata.render_layer_view(width=SECTION_SIZE, height=SECTION_SIZE), {"FINISHED"})
        pixels = array("f", [0.0]) * (SECTION_SIZE * SECTION_SIZE * 4)
        bpy.data.images["Strata Layer View"].pixels.foreach_get(pixels)
        return pixels

    def ring_of(self, pixels, x, y):
        """Which cap colour (0, 1, 2) the pixel shows, -1 for none, -2 for another colour."""
        p = pixels[(y * SECTION_SIZE + x) * 4:(y * SECTION_SIZE + x) * 4 + 4]
        if p[3] == 0.0:
            return -1
        light = [HEADLIGHT / math.pi + s for s in SKY]  # flat, facing the viewer: ambient = the sky
        for index, tint in enumerate(SECTION_TINTS):
            if all(abs(p[c] - srgb(tint[c] * light[c])) <= TOLERANCE for c in range(3)):
                return index
        return -2

    def assertRings(self, pixels, radii):
        """Rings of the three caps at `radii`; outside them, up to radius 1, the outer sphere's
        remaining surface (shaded, not a cap's colour), beyond it nothing."""
        pixel = SECTION_SCALE / SECTION_SIZE
        checked = 0
        for y in range(SECTION_SIZE):
            for x in range(SECTION_SIZE):
                d = math.hypot(-SECTION_SCALE / 2 + (x + 0.5) * pixel, -SECTION_SCALE / 2 + (y + 0.5) * pixel)
                if any(abs(d - r) <= pixel for r in (*radii, 1.0)):
                    continue  # within a pixel of an edge
                expected = -1 if d > 1.0 else -2 if d > radii[0] else 0 if d > radii[1] else 1 if d > radii[2] else 2
                self.assertEqual(self.ring_of(pixels, x, y), expected, f"pixel {x}, {y} at radius {d:.3f}")
                checked += 1
        self.assertGreater(checked, SECTION_SIZE * SECTION_SIZE // 2)

    def test_render_layer_view_with_section_view_on_shows_rings_in_the_three_tints(self):
        self.scene.strata.use_section = True
        self.assertRings(self.render(), SECTION_RADII)

    def test_with_section_view_off_the_spheres_are_whole(self):
        self.scene.strata.use_section = False
        pixels = self.render()
        self.assertEqual(self.ring_of(pixels, SECTION_SIZE // 2, SECTION_SIZE // 2), -2)  # the outer sphere's top

    def test_moving_the_plane_moves_the_cut(self):
        # cut at z = 0.5: the inner sphere's cap is a disc of radius sqrt(0.6^2 - 0.5^2); around
        # it the remaining surfaces of the inner layers below the cut are present too, as the
        # layer rule has it, so only the disc is one cap's colour
        self.scene.strata.use_section = True
        self.plane.location.z = 0.5
        pixels = self.render()
        pixel, disc = SECTION_SCALE / SECTION_SIZE, math.sqrt(0.6 ** 2 - 0.5 ** 2)
        inside = outside = 0
        for y in range(SECTION_SIZE):
            for x in range(SECTION_SIZE):
                d = math.hypot(-SECTION_SCALE / 2 + (x + 0.5) * pixel, -SECTION_SCALE / 2 + (y + 0.5) * pixel)
                if abs(d - disc) <= pixel:
                    continue
                ring = self.ring_of(pixels, x, y)
                if d < disc:
                    self.assertEqual(ring, 2, f"pixel {x}, {y} at radius {d:.3f}")
                    inside += 1
                else:
                    self.assertNotEqual(ring, 2, f"pixel {x}, {y} at radius {d:.3f}")
                    outside += 1
        self.assertGreater(inside, 100)

    def test_a_zero_scale_plane_is_refused_by_name(self):
        self.scene.strata.use_section = True
        self.plane.scale.z = 0.0
        with self.assertRaises(RuntimeError) as caught:
            bpy.ops.strata.render_layer_view(width=SECTION_SIZE, height=SECTION_SIZE)
        self.assertIn(self.plane.name, str(caught.exception))

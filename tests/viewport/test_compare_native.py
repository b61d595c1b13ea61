"""The GPU layer view against the CPU renderer (native/src/render/render.cpp) on the same view,
the same inputs and the same settings: the shading model and the selection rule are written
twice (shaders/strata_shading_lib.glsl and native/src/render/shading.cpp), and must agree.

For every case, over the pixels both images cover: mean absolute error <= 1/255 and at least
99.5 % of the pixels within 3/255 in every channel; and the pixels covered by one image only
(rasterization differences) are at most 0.5 % of the covered pixels, each of them on a
silhouette (a pixel whose 3 x 3 neighbourhood in the CPU image holds covered and uncovered
pixels). Why not exact: llvmpipe's and the CPU renderer's rasterizers both sample pixel centres
with a top-left rule, but on different fixed-point grids, so an edge pixel can fall on either
side; the GPU depth buffer is 32-bit float like the CPU's depth, yet the interpolation order
differs, so a layer's two nearly coincident fragments can swap; sRGB 8-bit texture decoding is
done by the GPU's table instead of the CPU's; float rounding of the shading differs slightly.
The metrics of each case are printed (and written to comparison.json next to the screenshots).
"""

import json
import math
import os
import sys
import unittest

import bpy

import viewport_helpers as vh

try:
    import numpy
except ImportError:  # Blender without numpy: the comparison needs it for a million pixels
    numpy = None

MAE_LIMIT = 1.0 / 255.0
WITHIN = 3.0 / 255.0
WITHIN_FRACTION = 0.995
COVERAGE_MISMATCH_FRACTION = 0.005

RESULTS = []

SPHERE_RADII = (1.0, 0.8, 0.6)
SPHERE_TINTS = ((0.9, 0.1, 0.1), (0.1, 0.8, 0.2), (0.2, 0.3, 0.9))


def strata_module(name):
    return sys.modules[f"strata.{name}"]


def compare(gpu_pixels, cpu_pixels, width, height):
    """Metrics of two sRGB straight-alpha RGBA images (bottom row first)."""
    gpu = numpy.frombuffer(gpu_pixels, dtype=numpy.float32).reshape(height, width, 4)
    cpu = numpy.frombuffer(cpu_pixels, dtype=numpy.float32).reshape(height, width, 4)
    gpu_covered, cpu_covered = gpu[..., 3] > 0.0, cpu[..., 3] > 0.0
    both = gpu_covered & cpu_covered
    one = gpu_covered ^ cpu_covered
    # silhouettes: CPU coverage changes within the 3 x 3 neighbourhood
    padded = numpy.pad(cpu_covered, 1, mode="edge")
    any_covered = numpy.zeros_like(cpu_covered)
    all_covered = numpy.ones_like(cpu_covered)
    for dy in (0, 1, 2):
        for dx in (0, 1, 2):
            window = padded[dy : dy + height, dx : dx + width]
            any_covered |= window
            all_covered &= window
    silhouette = any_covered & ~all_covered
    diff = numpy.abs(gpu[both] - cpu[both])  # rgba of pixels both cover
    worst = diff.max(axis=1) if diff.size else numpy.zeros(0)
    covered = int(cpu_covered.sum())
    return {
        "covered": covered,
        "both": int(both.sum()),
        "mae": float(diff.mean()) if diff.size else 0.0,
        "within_3": float((worst <= WITHIN + 1e-6).mean()) if worst.size else 1.0,
        "max_diff_255": float(worst.max() * 255.0) if worst.size else 0.0,
        "coverage_mismatch": int(one.sum()),
        "coverage_mismatch_off_silhouette": int((one & ~silhouette).sum()),
    }


@unittest.skipIf(numpy is None, "numpy is not available in this Blender")
class CompareWithNativeRendererTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.window, cls.area, cls.region = vh.view3d_area()
        cls.space = cls.area.spaces.active

    def setUp(self):
        self.viewport = strata_module("viewport")
        settings = bpy.context.scene.strata
        settings.view_mode, settings.shading, settings.v_alpha, settings.blend_opacity = "LAYERS", "PBR", 0.5, 0.5

    def tearDown(self):
        if self.viewport.is_enabled(self.space):
            with bpy.context.temp_override(window=self.window, area=self.area, region=self.region):
                bpy.ops.strata.layer_view_toggle()
        vh.redraw(1)

    def new_scene(self, kind, **options):
        for obj in list(bpy.data.objects):
            bpy.data.objects.remove(obj)
        if kind == "HOLE":
            self.build_hole_scene()
        elif kind == "SPHERES":
            self.build_sphere_scene()
        elif kind == "RTI":
            self.build_rti_scene()
        else:
            self.assertEqual(bpy.ops.strata.add_sample_artifact(kind=kind, **options), {"FINISHED"})
        self.layers = strata_module("bridge").layer_objects(bpy.context.scene)
        with bpy.context.temp_override(window=self.window, area=self.area, region=self.region):
            bpy.ops.view3d.view_all()
            self.assertEqual(bpy.ops.strata.layer_view_toggle(), {"FINISHED"})

    def build_hole_scene(self):
        """An outer sphere with a hole in its top, around a smaller sphere: looking into the hole
        the outer layer's nearest fragment is back facing (absent), the core shows."""
        import bmesh

        for index, (radius, cut) in enumerate(((1.0, 0.55), (0.6, None))):
            mesh = bpy.data.meshes.new(f"hole layer {index}")
            bm = bmesh.new()
            bmesh.ops.create_uvsphere(bm, u_segments=48, v_segments=24, radius=radius)
            if cut is not None:
                bmesh.ops.delete(bm, geom=[f for f in bm.faces if f.calc_center_median().z > cut], context="FACES")
            bm.to_mesh(mesh)
            bm.free()
            for polygon in mesh.polygons:
                polygon.use_smooth = True
            obj = bpy.data.objects.new(f"Hole Layer {index}", mesh)
            bpy.context.scene.collection.objects.link(obj)
            material = bpy.data.materials.new(f"hole material {index}")
            material.use_nodes = True
            bsdf = material.node_tree.nodes.get("Principled BSDF")
            bsdf.inputs["Base Color"].default_value = ((0.8, 0.3, 0.2, 1.0), (0.2, 0.5, 0.8, 1.0))[index]
            mesh.materials.append(material)
            obj.strata.is_layer = True
            obj.strata.layer_index = index

    def build_sphere_scene(self):
        """Nested spheres of radii 1.0, 0.8 and 0.6 about the origin, tinted (tint strength 1)."""
        import bmesh

        for index, (radius, tint) in enumerate(zip(SPHERE_RADII, SPHERE_TINTS)):
            mesh = bpy.data.meshes.new(f"sphere layer {index}")
            bm = bmesh.new()
            bmesh.ops.create_uvsphere(bm, u_segments=128, v_segments=64, radius=radius)
            bm.to_mesh(mesh)
            bm.free()
            obj = bpy.data.objects.new(f"Sphere Layer {index}", mesh)
            bpy.context.scene.collection.objects.link(obj)
            obj.strata.is_layer, obj.strata.layer_index = True, index
            obj.strata.tint, obj.strata.tint_strength = tint, 1.0

    def build_rti_scene(self):
        """A plate with an RTI attached by its UVs (an LRGB PTM of bumps whose biquadratic peaks at
        each pixel's normal) over a sphere layer, so RTI and PBR fragments share the image."""
        import tempfile
        from array import array

        size, k = 48, 0.5
        coefficients, rgb = array("f"), array("f")
        for y in range(size):
            for x in range(size):
                nu = 0.35 * math.sin(2 * math.pi * 3 * x / size)
                nv = 0.25 * math.cos(2 * math.pi * 2 * y / size)
                coefficients.extend([-k, -k, 0.0, 2 * k * nu, 2 * k * nv, 1.0 - k * (nu * nu + nv * nv)])
                rgb.extend((0.3 + 0.5 * x / size, 0.6, 0.2 + 0.6 * y / size))
        path = os.path.join(tempfile.mkdtemp(prefix="strata_rti_view_"), "plate.ptm")
        _strata = sys.modules["strata._strata"]
        _strata.rti_write(path, {"width": size, "height": size, "basis": "PTM", "color": "LRGB", "terms": 6,
                                 "format": "", "coefficients": coefficients, "rgb": rgb})
        bpy.ops.mesh.primitive_plane_add(size=2.0, location=(0.0, 0.0, 0.3))
        plate = bpy.context.active_object
        plate.name = "RTI Plate"
        plate.strata.is_layer = True
        plate.strata.layer_index = 0
        self.assertEqual(bpy.ops.strata.import_rti(filepath=path, size=size), {"FINISHED"})
        bpy.ops.mesh.primitive_uv_sphere_add(radius=0.6)
        core = bpy.context.active_object
        core.strata.is_layer = True
        core.strata.layer_index = 1

    def set_view(self, rotation, distance_scale=1.0, perspective="PERSP"):
        from mathutils import Euler

        r3d = self.space.region_3d
        r3d.view_perspective = perspective
        r3d.view_rotation = Euler(rotation).to_quaternion()
        r3d.view_distance *= distance_scale

    def check(self, name):
        vh.redraw(1)
        self.assertIsNone(self.viewport.error_message())
        gpu_pixels, width, height = self.viewport.renderer().read_composite(self.space.as_pointer())
        objects = self.viewport.visible_layers(bpy.context.scene)
        with bpy.context.temp_override(window=self.window, area=self.area, region=self.region):
            cpu_pixels = self.viewport.native_image(bpy.context, objects, width, height)
        metrics = compare(gpu_pixels, cpu_pixels, width, height)
        metrics["case"] = name
        metrics["size"] = [width, height]
        RESULTS.append(metrics)
        print(f"compare {name}: {json.dumps(metrics)}")
        out = os.environ.get("STRATA_SCREENSHOTS")
        if out:
            vh.screenshot_area(f"compare_{name}.png")
            with open(os.path.join(out, "comparison.json"), "w", encoding="utf-8") as handle:
                json.dump(RESULTS, handle, indent=1)
        self.assertGreater(metrics["covered"], 1000, "the scene is in view")
        self.assertLessEqual(metrics["mae"], MAE_LIMIT, name)
        self.assertGreaterEqual(metrics["within_3"], WITHIN_FRACTION, name)
        self.assertLessEqual(metrics["coverage_mismatch"], COVERAGE_MISMATCH_FRACTION * metrics["covered"], name)
        self.assertEqual(metrics["coverage_mismatch_off_silhouette"], 0, f"{name}: only silhouettes differ")
        return metrics

    def test_vessel_pbr_equal_weights_front_view(self):
        self.new_scene("VESSEL")
        self.set_view((math.radians(90), 0.0, 0.0))
        self.check("vessel_pbr_front")

    def test_vessel_highlighted_core_from_above_at_an_angle(self):
        self.new_scene("VESSEL")
        self.set_view((math.radians(55), 0.0, math.radians(40)), 0.8)
        self.layers[2].strata.highlight = True
        bpy.context.scene.strata.v_alpha = 0.8
        try:
            self.check("vessel_highlight_core")
        finally:
            self.layers[2].strata.highlight = False

    def test_vessel_normal_map_shading(self):
        self.new_scene("VESSEL")
        self.set_view((math.radians(80), 0.0, math.radians(-30)))
        bpy.context.scene.strata.shading = "NORMAL"
        self.check("vessel_normal")

    def test_vessel_geometry_shading_with_a_tinted_layer(self):
        self.new_scene("VESSEL")
        self.set_view((math.radians(100), 0.0, math.radians(20)))
        bpy.context.scene.strata.shading = "GEOMETRY"
        self.layers[1].strata.tint = (0.2, 0.6, 0.9)
        self.layers[1].strata.tint_strength = 0.7
        try:
            self.check("vessel_geometry_tint")
        finally:
            self.layers[1].strata.tint_strength = 0.0

    def test_vessel_orthographic_top_view(self):
        self.new_scene("VESSEL")
        self.set_view((0.0, 0.0, 0.0), 1.0, "ORTHO")
        self.check("vessel_ortho_top")

    def test_vessel_cut_open_by_the_near_plane(self):
        self.new_scene("VESSEL")
        self.set_view((math.radians(90), 0.0, 0.0))
        clip_start = self.space.clip_start
        self.space.clip_start = 0.97 * self.space.region_3d.view_distance  # just in front of the centre
        try:
            self.check("vessel_near_plane_cut")
        finally:
            self.space.clip_start = clip_start

    def test_a_missing_image_is_drawn_without_its_map_like_the_cpu_renderer_and_named_in_the_panel(self):
        import tempfile

        self.new_scene("VESSEL")
        self.set_view((math.radians(90), 0.0, 0.0))
        folder = tempfile.mkdtemp(prefix="strata_missing_view_")
        path = os.path.join(folder, "gone.png")
        source = bpy.data.images.new("Gone Source", 8, 8)
        source.filepath_raw = path
        source.file_format = "PNG"
        source.save()
        image = bpy.data.images.load(path, check_existing=False)
        os.remove(path)
        os.rmdir(folder)
        image.reload()  # its file is gone: no pixels
        outer = self.layers[0]
        tree = outer.material_slots[0].material.node_tree
        node = tree.nodes.new("ShaderNodeTexImage")
        node.image = image
        bsdf = next(n for n in tree.nodes if n.type == "BSDF_PRINCIPLED")
        tree.links.new(node.outputs["Color"], bsdf.inputs["Base Color"])
        self.check("vessel_missing_image")  # still drawn, the same as the CPU renderer's image
        notes = self.viewport.notes()
        self.assertEqual(len(notes), 1, notes)
        self.assertIn(f"layer '{outer.name}': image '{image.name}' has no pixels", notes[0])
        self.assertIn("shown without that map", notes[0])

    def test_vessel_with_its_maps_read_from_png_files_draws_blenders_own_textures_like_the_cpu_renderer(self):
        import tempfile

        self.new_scene("VESSEL")
        self.set_view((math.radians(70), 0.0, math.radians(30)))
        vh.redraw(1)  # the view's first frame, with the vessel's own (generated) maps
        folder = tempfile.mkdtemp(prefix="strata_png_maps_")
        nodes = [node for obj in self.layers for slot in obj.material_slots if slot.material and slot.material.node_tree
                 for node in slot.material.node_tree.nodes if node.type == "TEX_IMAGE" and node.image is not None]
        self.assertGreaterEqual(len({node.image.name for node in nodes}), 2, "the vessel has a colour and a data map")
        loaded = {}
        for node in nodes:  # each map as an 8-bit PNG file, as scans have them
            if node.image.name not in loaded:
                path = os.path.join(folder, f"{len(loaded)}.png")
                node.image.save_render(path)
                image = bpy.data.images.load(path, check_existing=False)
                image.colorspace_settings.name = node.image.colorspace_settings.name
                loaded[node.image.name] = image
            node.image = loaded[node.image.name]
        spaces = {image.colorspace_settings.name for image in loaded.values()}
        stats = self.viewport.renderer().stats
        before = stats["textures_from_blender"]
        self.check("vessel_png_maps")  # Blender's texture of each map: the same image as the CPU renderer's
        self.assertEqual(stats["textures_from_blender"] - before, len(loaded), spaces)
        self.assertEqual(self.viewport.notes(), [])

    def test_vessel_alpha_blend_comparison_mode(self):
        self.new_scene("VESSEL")
        self.set_view((math.radians(70), 0.0, math.radians(30)))
        bpy.context.scene.strata.view_mode = "ALPHA_BLEND"
        self.check("vessel_alpha_blend")

    def test_plates_pbr(self):
        self.new_scene("PLATES", detail=0)
        self.set_view((math.radians(50), 0.0, math.radians(25)))
        self.check("plates_pbr")

    def test_rti_layer_relit_in_every_mode_like_the_cpu_renderer(self):
        self.new_scene("RTI")
        self.set_view((math.radians(35), 0.0, math.radians(20)))
        settings = self.layers[0].strata_rti
        settings.azimuth, settings.elevation = math.radians(200.0), math.radians(35.0)
        for mode in ("STANDARD", "SPECULAR", "DIFFUSE_GAIN", "NORMALS"):
            settings.mode = mode
            self.check(f"rti_{mode.lower()}")
        settings.mode = "STANDARD"
        before = self.check("rti_light_before")
        settings.azimuth = math.radians(20.0)  # the light moves: the GPU follows without re-upload
        uploads = self.viewport.renderer().stats["texture_uploads"]
        after = self.check("rti_light_after")
        self.assertEqual(self.viewport.renderer().stats["texture_uploads"], uploads)
        self.assertNotEqual(before, after)

    def test_vessel_measure_shading_shows_the_coatings_thickness_through_the_paint(self):
        self.new_scene("VESSEL")
        self.set_view((math.radians(80), 0.0, math.radians(15)))
        self.assertEqual(bpy.ops.strata.measure_thickness(), {"FINISHED"})
        settings = bpy.context.scene.strata
        settings.shading, settings.v_alpha = "MEASURE", 0.8
        settings.measure_range_auto = False
        settings.measure_range = (0.0035, 0.0055)  # the sample's 4 mm paint and 5 mm coating
        self.layers[1].strata.highlight = True
        try:
            measured = self.check("vessel_measure_thickness")
            gpu_pixels, width, height = self.viewport.renderer().read_composite(self.space.as_pointer())
            image = numpy.frombuffer(gpu_pixels, dtype=numpy.float32).reshape(height, width, 4)
            covered = image[image[..., 3] > 0]
            # viridis near its top end (the coating's 5 mm, 80 % of the weight): green over blue
            self.assertGreater(float(numpy.median(covered[:, 1])), float(numpy.median(covered[:, 2])))
            self.assertGreater(measured["covered"], 1000)
        finally:
            self.layers[1].strata.highlight = False
            settings.measure_range_auto = True

    def test_hole_in_the_outer_layer_shows_the_core_like_the_cpu_renderer(self):
        self.new_scene("HOLE")
        self.set_view((math.radians(30), 0.0, 0.0))
        self.layers[1].strata.highlight = True
        bpy.context.scene.strata.v_alpha = 1.0  # only the core: the outer layer adds nothing
        self.check("hole_core_only")
        bpy.context.scene.strata.v_alpha = 0.5
        self.layers[1].strata.highlight = False
        self.check("hole_equal")

    # --- the section view (docs/section.md)

    def add_section(self, rotation=(0.0, 0.0, 0.0)):
        with bpy.context.temp_override(window=self.window, area=self.area, region=self.region):
            self.assertEqual(bpy.ops.strata.add_section(), {"FINISHED"})
        plane = bpy.context.view_layer.objects.active
        plane.rotation_euler = rotation
        bpy.context.scene.strata.use_section = True
        return plane

    def tear_down_section(self):
        bpy.context.scene.strata.use_section = False

    def test_vessel_sawn_in_half_by_a_section_like_the_cpu_renderer(self):
        self.new_scene("VESSEL")
        self.add_section((math.radians(90), 0.0, math.radians(30)))  # upright, through the axis
        self.layers[1].strata.tint, self.layers[1].strata.tint_strength = (0.2, 0.6, 0.9), 0.5
        try:
            self.set_view((math.radians(75), 0.0, math.radians(10)))
            self.check("vessel_section")
            self.set_view((math.radians(60), 0.0, math.radians(-40)), 0.8)
            self.layers[2].strata.highlight = True
            bpy.context.scene.strata.v_alpha = 0.8
            self.check("vessel_section_highlight")
            bpy.context.scene.strata.view_mode = "ALPHA_BLEND"
            self.check("vessel_section_alpha_blend")
        finally:
            self.layers[1].strata.tint_strength = 0.0
            self.layers[2].strata.highlight = False
            self.tear_down_section()

    def test_nested_spheres_cut_through_the_centre_show_rings_in_the_three_tints_on_gpu_and_cpu(self):
        self.new_scene("SPHERES")
        self.add_section()
        self.set_view((0.0, 0.0, 0.0), 1.0, "ORTHO")  # along the plane's normal, from the removed side
        try:
            self.check("spheres_section_rings")
            gpu_pixels, width, height = self.viewport.renderer().read_composite(self.space.as_pointer())
            objects = self.viewport.visible_layers(bpy.context.scene)
            with bpy.context.temp_override(window=self.window, area=self.area, region=self.region):
                cpu_pixels = self.viewport.native_image(bpy.context, objects, width, height)
            rays = self.space.region_3d.perspective_matrix.inverted()
            # world units per pixel along x, from two pixel centres
            left = rays @ Vector_((2.0 * 0.5 / width - 1.0, 0.0, 0.0))
            right = rays @ Vector_((2.0 * 1.5 / width - 1.0, 0.0, 0.0))
            pixel = (right - left).length
            sky, light = (0.30, 0.31, 0.34), 2.5 / math.pi
            caps = numpy.array([[srgb_(t * (light + s)) for t, s in zip(tint, sky)] for tint in SPHERE_TINTS])
            ys, xs = numpy.mgrid[0:height, 0:width]
            ndc = numpy.stack([2.0 * (xs + 0.5) / width - 1.0, 2.0 * (ys + 0.5) / height - 1.0], axis=-1)
            m = numpy.array(rays)
            world_x = m[0, 0] * ndc[..., 0] + m[0, 1] * ndc[..., 1] + m[0, 3]
            world_y = m[1, 0] * ndc[..., 0] + m[1, 1] * ndc[..., 1] + m[1, 3]
            radius = numpy.hypot(world_x, world_y)
            expected = numpy.full((height, width), -1)
            for index, r in enumerate(SPHERE_RADII):
                expected[radius < r] = index
            away = numpy.ones((height, width), dtype=bool)
            for r in SPHERE_RADII:
                away &= numpy.abs(radius - r) > pixel  # within 1 pixel of an edge: either colour
            self.assertGreater(int(away.sum()), 10000)
            for name, pixels in (("GPU", gpu_pixels), ("CPU", cpu_pixels)):
                image = numpy.frombuffer(pixels, dtype=numpy.float32).reshape(height, width, 4)
                ring = numpy.full((height, width), -2)
                ring[image[..., 3] == 0.0] = -1
                for index in range(3):
                    close = numpy.abs(image[..., :3] - caps[index]).max(axis=-1) <= WITHIN
                    ring[close & (image[..., 3] > 0.0)] = index
                wrong = away & (ring != expected)
                self.assertEqual(int(wrong.sum()), 0, f"{name}: {int(wrong.sum())} pixels off their ring")
        finally:
            self.tear_down_section()


def Vector_(ndc):
    from mathutils import Vector

    return Vector((*ndc, 1.0))


def srgb_(c):
    c = min(max(c, 0.0), 1.0)
    return c * 12.92 if c <= 0.0031308 else 1.055 * c ** (1 / 2.4) - 0.055

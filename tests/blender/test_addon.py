"""The add-on registers cleanly, its settings exist with their documented names, and the
layer model operators do what the panel promises."""

import importlib
import inspect
import os
import sys
import unittest
from array import array

import addon_utils
import bpy

import helpers
from strata import _strata, bridge
from strata.pure import layers


class RegistrationTest(unittest.TestCase):
    def test_unregister_then_register_leaves_no_classes_or_properties_behind(self):
        addon_utils.disable(helpers.addon_module(), default_set=True)
        self.assertFalse(hasattr(bpy.types, "STRATA_PT_main"))
        self.assertFalse(hasattr(bpy.types, "STRATA_OT_make_layers"))
        self.assertFalse(hasattr(bpy.types.Object, "strata"))
        self.assertFalse(hasattr(bpy.types.Scene, "strata"))
        addon_utils.enable(helpers.addon_module(), default_set=True)
        self.assertTrue(hasattr(bpy.types, "STRATA_PT_main"))
        self.assertTrue(hasattr(bpy.types.Object, "strata"))

    def test_a_script_reload_reruns_every_submodule_in_an_order_that_leaves_nothing_stale(self):
        package = sys.modules["strata"]
        folder = os.path.dirname(package.__file__)
        on_disk = []  # dotted names below the package: a subpackage by its folder, its modules inside it
        for parent, folders, files in os.walk(folder):
            folders[:] = [f for f in folders if f != "__pycache__"]
            prefix = os.path.relpath(parent, folder).replace(os.sep, ".")
            for name in files:
                stem = os.path.splitext(name)[0]
                if not name.endswith(".py") or (prefix == "." and stem == "__init__"):
                    continue
                on_disk.append(prefix if stem == "__init__" else stem if prefix == "." else f"{prefix}.{stem}")
        self.assertEqual(sorted(package.SUBMODULES), sorted(on_disk))

        def defined(module):
            return [v for v in vars(module).values()
                    if (inspect.isfunction(v) or inspect.isclass(v)) and v.__module__ == module.__name__]

        # (a submodule imported only when first needed, viewport.shaders in the background, is simply loaded anew)
        loaded = [name for name in package.SUBMODULES if f"strata.{name}" in sys.modules]
        self.assertGreater(len(loaded), 15)
        old = {name: defined(sys.modules[f"strata.{name}"]) for name in loaded}
        package.unregister()  # what Reload Scripts does with an enabled add-on
        importlib.reload(package)
        package.register()
        for name in loaded:
            module = sys.modules[f"strata.{name}"]
            fresh = defined(module)
            if not old[name] and name == "pure":
                continue  # pure/__init__.py only documents the package: nothing to see reloaded
            self.assertTrue(fresh, name)
            self.assertFalse({id(v) for v in fresh} & {id(v) for v in old[name]}, f"{name} was not reloaded")
            # what it took from another submodule (names, base classes) is that module's new copy
            used = [v for v in vars(module).values() if inspect.isfunction(v) or inspect.isclass(v)]
            used += [base for cls in fresh if inspect.isclass(cls) for base in cls.__mro__]
            for value in used:
                owner = getattr(value, "__module__", "") or ""
                top_level = "." not in getattr(value, "__qualname__", ".")  # not a closure or nested class
                if top_level and owner.startswith("strata.") and owner != "strata._strata":
                    self.assertIs(getattr(sys.modules[owner], value.__name__, None), value,
                                  f"{name} holds an old {owner}.{value.__name__}")
        self.assertIs(bpy.types.STRATA_OT_export_print, sys.modules["strata.export"].STRATA_OT_export_print)

    def test_documented_settings_exist_with_their_defaults(self):
        scene = helpers.reset_scene()
        settings = scene.strata
        self.assertEqual(settings.view_mode, "LAYERS")
        self.assertEqual(settings.shading, "PBR")
        self.assertAlmostEqual(settings.v_alpha, 0.5)
        for name in ("epoch", "export_dir", "last_export_dir", "inset", "export_stl", "export_png", "export_obj",
                     "export_3mf"):
            self.assertTrue(hasattr(settings, name), name)
        obj = helpers.add_cube("Probe")
        for name in ("is_layer", "layer_index", "highlight", "tint", "tint_strength", "is_window"):
            self.assertTrue(hasattr(obj.strata, name), name)

    def test_native_module_reports_version_matching_bl_info_and_manifest(self):
        import strata

        if hasattr(strata, "bl_info"):  # a legacy add-on (Blender 4.2+ drops bl_info from an extension)
            self.assertEqual(_strata.__version__, ".".join(map(str, strata.bl_info["version"])))
        for folder in (f"{helpers.build_dir()}/strata", os.path.dirname(strata.__file__)):  # staged, installed
            manifest = open(f"{folder}/blender_manifest.toml", encoding="utf-8").read()
            self.assertIn(f'version = "{_strata.__version__}"', manifest)
        self.assertEqual(_strata.build_flags["limited_api"], "3.11")


class MakeLayersTest(unittest.TestCase):
    def setUp(self):
        helpers.reset_scene()

    def test_selected_meshes_become_layers_ordered_outermost_first(self):
        small = helpers.add_cube("Small", size=1.0)
        large = helpers.add_cube("Large", size=3.0)
        middle = helpers.add_cube("Middle", size=2.0)
        helpers.select_only([small, large, middle])
        self.assertEqual(bpy.ops.strata.make_layers(), {"FINISHED"})
        ordered = bridge.layer_objects(bpy.context.scene)
        self.assertEqual([o.name for o in ordered], ["Large", "Middle", "Small"])
        self.assertEqual([o.strata.layer_index for o in ordered], [0, 1, 2])
        self.assertEqual(len({tuple(round(c, 3) for c in o.strata.tint) for o in ordered}), 3, "tints are distinct")

    def test_a_scaled_object_is_ordered_by_its_world_size(self):
        a = helpers.add_cube("LooksSmall", size=1.0)
        a.scale = (4.0, 4.0, 4.0)
        b = helpers.add_cube("LooksLarge", size=2.0)
        helpers.select_only([b, a])
        bpy.ops.strata.make_layers()
        self.assertEqual([o.name for o in bridge.layer_objects(bpy.context.scene)], ["LooksSmall", "LooksLarge"])

    def test_make_layers_without_a_mesh_selected_fails_with_a_message(self):
        bpy.ops.object.empty_add()
        with self.assertRaises(RuntimeError):
            bpy.ops.strata.make_layers()

    def test_move_layer_swaps_with_the_neighbour_and_keeps_indices_dense(self):
        objs = [helpers.add_cube(n, size=s) for n, s in (("A", 3), ("B", 2), ("C", 1))]
        helpers.select_only(objs)
        bpy.ops.strata.make_layers()
        bpy.context.view_layer.objects.active = objs[2]
        self.assertEqual(bpy.ops.strata.move_layer(direction="OUTWARD"), {"FINISHED"})
        self.assertEqual([o.name for o in bridge.layer_objects(bpy.context.scene)], ["A", "C", "B"])
        self.assertEqual(sorted(o.strata.layer_index for o in objs), [0, 1, 2])


class AddWindowTest(unittest.TestCase):
    def test_window_is_a_marked_cube_empty_opening_the_front_of_the_selection(self):
        helpers.reset_scene()
        cube = helpers.add_cube("Body", size=2.0)
        helpers.select_only([cube])
        self.assertEqual(bpy.ops.strata.add_window(), {"FINISHED"})
        window = bpy.context.active_object
        self.assertEqual(window.type, "EMPTY")
        self.assertEqual(window.empty_display_type, "CUBE")
        self.assertTrue(window.strata.is_window)
        self.assertEqual(bridge.window_objects(bpy.context.scene), [window])
        # the box reaches from in front of the cube (y = -2) to its middle (y = 0)
        matrix = bridge.window_matrix(window)
        front = matrix @ __import__("mathutils").Vector((0, -1, 0))
        back = matrix @ __import__("mathutils").Vector((0, 1, 0))
        self.assertAlmostEqual(front.y, -2.0, places=5)
        self.assertAlmostEqual(back.y, 0.0, places=5)


class BridgeTest(unittest.TestCase):
    def setUp(self):
        helpers.reset_scene()

    def test_bridge_arrays_equal_blenders_own_data_for_a_moved_cube(self):
        cube = helpers.add_cube("Cube", size=2.0, location=(10.0, 0.0, 0.0))
        depsgraph = bpy.context.evaluated_depsgraph_get()
        data = bridge.mesh_arrays(cube, depsgraph, uvs=True, normals=True, tangents=True)
        self.assertEqual(len(data["positions"]), 8 * 3)
        self.assertEqual(len(data["tri_vertices"]), 12 * 3)
        self.assertEqual(len(data["loop_uvs"]), 24 * 2)
        self.assertEqual(len(data["loop_tangents"]), 24 * 4)
        # world space: the cube spans x 9..11
        xs = data["positions"][0::3]
        self.assertAlmostEqual(min(xs), 9.0, places=5)
        self.assertAlmostEqual(max(xs), 11.0, places=5)
        # the same corners Blender stores, in the same order
        for i, vertex in enumerate(cube.data.vertices):
            world = cube.matrix_world @ vertex.co
            self.assertAlmostEqual(data["positions"][3 * i], world.x, places=5)
            self.assertAlmostEqual(data["positions"][3 * i + 2], world.z, places=5)
        # UVs are Blender's own (v measured from the bottom of the image)
        expected_uv = [c for loop in cube.data.uv_layers.active.data for c in loop.uv]
        self.assertEqual(list(data["loop_uvs"]), array("f", expected_uv).tolist())
        check = _strata.mesh_check(**data)
        self.assertEqual(check["triangle_count"], 12)
        self.assertEqual(check["degenerate_triangles"], 0)
        self.assertEqual(check["bbox_min"], (9.0, -1.0, -1.0))

    def test_modifiers_are_applied_and_a_mirrored_object_stays_outward(self):
        cube = helpers.add_cube("Cube", size=2.0)
        cube.modifiers.new("Subdivision", "SUBSURF").levels = 1
        cube.scale = (-1.0, 1.0, 1.0)
        depsgraph = bpy.context.evaluated_depsgraph_get()
        data = bridge.mesh_arrays(cube, depsgraph, uvs=False, normals=True)
        self.assertEqual(len(data["tri_vertices"]) // 3, 24 * 2, "subdivided once: 24 quads -> 48 triangles")
        # signed volume > 0 means triangles are counter-clockwise seen from outside
        p, t = data["positions"], data["tri_vertices"]
        volume = 0.0
        for i in range(0, len(t), 3):
            a, b, c = (p[3 * t[i + k] : 3 * t[i + k] + 3] for k in range(3))
            volume += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                       + a[2] * (b[0] * c[1] - b[1] * c[0])) / 6.0
        self.assertGreater(volume, 0.0)
        # split normals point outward too: the corner normals of the +z face are +z
        self.assertGreater(max(data["loop_normals"][2::3]), 0.9)


    def test_triangles_and_corner_normals_match_blenders_own_for_mixed_smooth_and_flat_faces(self):
        bpy.ops.mesh.primitive_uv_sphere_add(segments=12, ring_count=8, location=(1.0, 2.0, 0.5))
        sphere = bpy.context.active_object
        sphere.rotation_euler = (0.3, 0.2, 0.1)
        sphere.scale = (1.0, 2.0, 0.5)
        smooth = [i % 3 != 0 for i in range(len(sphere.data.polygons))]
        sphere.data.polygons.foreach_set("use_smooth", smooth)
        sphere.data.update()
        depsgraph = bpy.context.evaluated_depsgraph_get()
        data = bridge.mesh_arrays(sphere, depsgraph)

        # what Blender draws: object-space normals turned by the normal matrix; in 3.x smooth
        # faces use the vertex normal (no auto smooth), in 4.1+ the corner normals
        local = sphere.evaluated_get(depsgraph).data
        local.calc_loop_triangles()
        loops = [i for tri in local.loop_triangles for i in tri.loops]
        self.assertEqual(list(data["tri_loops"]), loops, "same triangles, same corner order as Blender")
        if "corner_normals" in local.bl_rna.properties:
            expected_local = [n.vector for n in local.corner_normals]
        else:
            expected_local = []
            for polygon in local.polygons:
                for loop_index in polygon.loop_indices:
                    vertex = local.loops[loop_index].vertex_index
                    expected_local.append(local.vertices[vertex].normal if polygon.use_smooth else polygon.normal)
        normal_matrix = sphere.matrix_world.to_3x3().inverted().transposed()
        expected = [c for n in expected_local for c in (normal_matrix @ n).normalized()]
        worst = max(abs(a - b) for a, b in zip(data["loop_normals"], expected))
        self.assertLess(worst, 2e-3, "corner normals agree with the normals Blender draws")

    def test_material_indices_follow_the_faces_material_slots(self):
        cube = helpers.add_cube("Two Materials")
        for name in ("Stone", "Paint"):
            cube.data.materials.append(bpy.data.materials.new(name))
        cube.data.polygons[2].material_index = 1
        data = bridge.mesh_arrays(cube, bpy.context.evaluated_depsgraph_get())
        self.assertEqual(data["material_count"], 2)
        self.assertEqual(list(data["tri_materials"]), [1 if t // 2 == 2 else 0 for t in range(12)])

    def test_ngon_caps_are_triangulated_into_their_full_area(self):
        bpy.ops.mesh.primitive_cylinder_add(vertices=10, radius=1.0, depth=2.0, end_fill_type="NGON")
        cylinder = bpy.context.active_object
        data = bridge.mesh_arrays(cylinder, bpy.context.evaluated_depsgraph_get())
        self.assertEqual(len(data["tri_vertices"]) // 3, 10 * 2 + 2 * 8)
        check = _strata.mesh_check(**data)
        self.assertEqual(check["degenerate_triangles"], 0)


class MeshCheckBoundaryTest(unittest.TestCase):
    """Every bad buffer raises strata.Error naming the argument; nothing crashes Blender."""

    positions = array("f", [0, 0, 0, 1, 0, 0, 0, 1, 0])
    triangles = array("i", [0, 1, 2])

    def assert_error(self, message_part, *args, **kwargs):
        with self.assertRaises(_strata.Error) as caught:
            _strata.mesh_check(*args, **kwargs)
        self.assertIn(message_part, str(caught.exception))
        self.assertIsInstance(caught.exception, ValueError)

    def test_wrong_dtype_names_the_argument(self):
        self.assert_error("positions: must hold float32", array("d", [0.0] * 9), self.triangles)
        self.assert_error("tri_vertices: must hold int32", self.positions, array("q", [0, 1, 2]))

    def test_wrong_length_and_out_of_range_index_are_refused(self):
        self.assert_error("not a whole number of 3-value elements", array("f", [0.0] * 7), self.triangles)
        self.assert_error("uses vertex 3", self.positions, array("i", [0, 1, 3]))
        self.assert_error("uses vertex -1", self.positions, array("i", [0, -1, 2]))
        self.assert_error("loop_normals: has 3 corners but loop_uvs has 2", self.positions, self.triangles, loop_uvs=array("f", [0.0] * 4),
                          loop_normals=array("f", [0.0] * 9))

    def test_non_buffers_and_unknown_arguments_are_refused(self):
        self.assert_error("must be a buffer", [0.0] * 9, self.triangles)
        with self.assertRaises(TypeError):
            _strata.mesh_check(self.positions, self.triangles, colours=None)

    def test_bytearray_and_memoryview_inputs_are_accepted(self):
        result = _strata.mesh_check(bytearray(self.positions.tobytes()), memoryview(self.triangles))
        self.assertEqual(result["triangle_count"], 1)
        self.assertEqual(result["bbox_max"], (1.0, 1.0, 0.0))

    def test_numpy_arrays_are_accepted_when_numpy_is_present(self):
        try:
            import numpy
        except ImportError:
            self.skipTest("numpy is not installed in this Blender")
        p = numpy.array(self.positions, dtype=numpy.float32).reshape(-1, 3)
        t = numpy.array(self.triangles, dtype=numpy.int32).reshape(-1, 3)
        self.assertEqual(_strata.mesh_check(p, t)["vertex_count"], 3)
        self.assert_error("shape (1, 9)", p.reshape(1, 9), t)
        self.assert_error("C-contiguous", numpy.asfortranarray(numpy.zeros((3, 3), numpy.float32)).T[:, :2].T, t)


class LayersLogicTest(unittest.TestCase):
    """The bpy-free weight rule mirrors ARCHITECTURE.md §4."""

    def test_weights_sum_to_one_and_follow_v_alpha(self):
        w = layers.weights([True, False, False], 0.7)
        self.assertAlmostEqual(sum(w), 1.0)
        self.assertAlmostEqual(w[0], 0.7)
        self.assertAlmostEqual(w[1], 0.15)
        self.assertEqual(layers.weights([False, False], 0.9), [0.5, 0.5])

    def test_v_alpha_one_without_a_highlighted_layer_present_is_uncovered(self):
        w = layers.weights([True, False], 1.0)
        self.assertIsNone(layers.composite([(1, 0, 0), (0, 1, 0)], [False, True], w))
        self.assertEqual(layers.composite([(1, 0, 0), (0, 1, 0)], [True, True], w), (1.0, 0.0, 0.0))



class MaterialMapsTest(unittest.TestCase):
    def test_a_linked_image_replaces_the_sockets_own_value_as_in_blender(self):
        from strata import sample
        from strata.pure import materials

        helpers.reset_scene()
        image = bpy.data.images.new("Paint", 4, 4)
        material = sample.principled_material("Painted", base_color=(0.8, 0.8, 0.8, 1.0), roughness=0.5,
                                              base_image=image)
        maps = materials.material_maps(material)
        self.assertEqual(maps["base_color"], image)
        self.assertEqual(maps["base_color_factor"], (1.0, 1.0, 1.0, 1.0))
        self.assertAlmostEqual(maps["roughness_factor"], 0.5, "unlinked: the socket's value")



class SampleArtifactTest(unittest.TestCase):
    def test_the_sample_vessel_passes_validate_layers_closed_outward_and_nested(self):
        from strata import validation

        helpers.reset_scene()
        self.assertEqual(bpy.ops.strata.add_sample_artifact(kind="VESSEL"), {"FINISHED"})
        report = validation.validate_scene(bpy.context.scene, bpy.context.evaluated_depsgraph_get())
        self.assertEqual(len(report["layers"]), 3)
        for layer in report["layers"]:
            self.assertTrue(layer["closed"], layer["name"])
            self.assertEqual(layer["orientation"], "OUTWARD", layer["name"])
            self.assertEqual(layer["self_intersections"], 0, layer["name"])
        self.assertEqual([p["nesting"] for p in report["pairs"]], ["INSIDE", "INSIDE"])


if __name__ == "__main__":
    unittest.main()

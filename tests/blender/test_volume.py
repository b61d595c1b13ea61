"""strata.import_volume: synthetic phantoms (a shell around a core; a hollow ball with an
inclusion) as MetaImage, headerless raw and real OpenVDB files become one closed layer per
threshold, outermost first, sized by voxel size and unit; bad input raises and leaves the scene
as it was. The .vdb files are written by OpenVDB's own Python module: Debian's pyopenvdb
(python3-openvdb) in Blender 3.4, the openvdb module the bpy 4.5 wheel bundles."""

import math
import os
import sys
import unittest
from array import array

import bmesh
import bpy

from helpers import reset_scene, temp_dir

from strata import _strata, volume
from strata.pure import vdb_file

N = 40
VOXEL = 0.5  # mm
R_OUTER, R_CORE = 8.0, 4.0  # mm


def phantom():
    c = (N - 1) / 2.0
    values = array("f")
    for z in range(N):
        for y in range(N):
            for x in range(N):
                r = VOXEL * math.sqrt((x - c) ** 2 + (y - c) ** 2 + (z - c) ** 2)
                values.append(3000.0 if r <= R_CORE else (1000.0 if r <= R_OUTER else 0.0))
    return values


def closed_manifold(obj):
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    ok = all(e.is_manifold for e in bm.edges) and 2 * len(bm.edges) == sum(len(f.verts) for f in bm.faces)
    bm.free()
    return ok


def components(obj):
    """Connected pieces of a mesh (by shared vertices)."""
    parent = list(range(len(obj.data.vertices)))

    def find(v):
        while parent[v] != v:
            parent[v] = parent[parent[v]]
            v = parent[v]
        return v

    for edge in obj.data.edges:
        a, b = find(edge.vertices[0]), find(edge.vertices[1])
        parent[a] = b
    return len({find(v) for v in range(len(parent))})


def openvdb():
    """OpenVDB's Python module: pyopenvdb (Debian's python3-openvdb, for Blender 3.4's Python), or the
    openvdb module inside the bpy wheel (Blender 4.5), whose folder bpy does not put on sys.path."""
    try:
        import pyopenvdb

        return pyopenvdb
    except ImportError:
        pass
    bundled = os.path.join(bpy.utils.resource_path("LOCAL"), "python", "lib", "python%d.%d" % sys.version_info[:2],
                           "site-packages")
    if bundled not in sys.path:
        sys.path.append(bundled)
    try:
        import openvdb as module
    except ImportError:
        if (4, 2, 0) <= bpy.app.version < (4, 3, 0):  # 4.2's module has the library, not its Python module
            raise unittest.SkipTest("the bpy 4.2 module bundles no OpenVDB Python module to write the .vdb "
                                    "phantoms with") from None
        raise  # elsewhere this means scripts/setup.sh was not run

    return module


def write_vdb(path, values, voxel, grid_name="density", vector=False):
    """A real .vdb: `values` (numpy, indexed [x][y][z]) as a fog volume with cubic voxels."""
    vdb = openvdb()
    grid = vdb.Vec3SGrid() if vector else vdb.FloatGrid()
    grid.copyFromArray(values)
    grid.name = grid_name
    grid.gridClass = vdb.GridClass.FOG_VOLUME
    grid.transform = vdb.createLinearTransform(voxelSize=voxel)
    vdb.write(path, grids=[grid])


def ball_phantom(n, voxel, shells):
    """numpy [x][y][z]: value of the innermost of `shells` ((radius, value), outermost first) holding
    each voxel centre, 0 outside; centred at voxel (n - 1) / 2."""
    import numpy

    c = (n - 1) / 2.0
    x, y, z = numpy.mgrid[0:n, 0:n, 0:n]
    r = voxel * numpy.sqrt((x - c) ** 2 + (y - c) ** 2 + (z - c) ** 2)
    values = numpy.zeros((n, n, n), numpy.float32)
    for radius, value in shells:
        values[r <= radius] = value
    return values


def scene_state():
    return {kind: sorted(i.name for i in getattr(bpy.data, kind))
            for kind in ("objects", "meshes", "volumes", "materials", "collections")}


class LayersInAMetreScene:
    """An empty scene in metres before each test; the scene's layers, outermost first."""

    def setUp(self):
        reset_scene()
        bpy.context.scene.unit_settings.scale_length = 1.0

    def layers(self):
        return sorted((o for o in bpy.context.scene.objects if o.type == "MESH" and o.strata.is_layer),
                      key=lambda o: o.strata.layer_index)


class ImportVolumeTest(LayersInAMetreScene, unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.folder = temp_dir("volume")
        cls.values = phantom()
        cls.mhd = os.path.join(cls.folder, "phantom.mhd")
        _strata.volume_write_metaimage(cls.mhd, cls.values, (N, N, N), spacing=(VOXEL, VOXEL, VOXEL),
                                       voxel_type="UINT16")
        cls.raw = os.path.join(cls.folder, "headerless.raw")
        with open(cls.raw, "wb") as handle:
            array("H", (int(v) for v in cls.values)).tofile(handle)

    def assert_phantom_layers(self, units_per_mm):
        layers = self.layers()
        self.assertEqual(len(layers), 2)
        self.assertEqual([o.strata.layer_index for o in layers], [0, 1])
        for obj, radius in zip(layers, (R_OUTER, R_CORE)):
            self.assertTrue(closed_manifold(obj), obj.name)
            for d in obj.dimensions:
                self.assertAlmostEqual(d, 2 * radius * units_per_mm, delta=2 * VOXEL * units_per_mm)
        self.assertGreater(layers[0].dimensions.x, layers[1].dimensions.x)  # outermost first

    def test_metaimage_gives_two_closed_layers_outermost_first_in_metres(self):
        result = bpy.ops.strata.import_volume(filepath=self.mhd, thresholds="2000, 500", max_triangles=0)
        self.assertEqual(result, {"FINISHED"})
        self.assert_phantom_layers(0.001)  # mm voxels, a scene in metres
        self.assertEqual(self.layers()[0]["strata_threshold"], 500.0)

    def test_scene_in_millimetres_keeps_millimetre_sizes(self):
        bpy.context.scene.unit_settings.scale_length = 0.001
        bpy.ops.strata.import_volume(filepath=self.mhd, thresholds="500 2000", max_triangles=0)
        self.assert_phantom_layers(1.0)

    def test_headerless_raw_with_dimensions_and_a_triangle_budget(self):
        result = bpy.ops.strata.import_volume(filepath=self.raw, thresholds="500, 2000", raw_dimensions=(N, N, N),
                                              raw_type="UINT16", voxel_size=(VOXEL, VOXEL, VOXEL), smooth=3,
                                              max_triangles=1200)
        self.assertEqual(result, {"FINISHED"})
        self.assert_phantom_layers(0.001)
        for obj in self.layers():
            self.assertLessEqual(len(obj.data.polygons), 1200)

    def test_blender_volume_to_mesh_route_gives_layers_outermost_first(self):
        # the path .vdb files take: a Blender volume object (here made from meshes by Mesh to Volume)
        bpy.ops.mesh.primitive_uv_sphere_add(radius=1.0)
        sphere = bpy.context.active_object
        volume_data = bpy.data.volumes.new("Scan")
        scan = bpy.data.objects.new("Scan", volume_data)
        bpy.context.scene.collection.objects.link(scan)
        modifier = scan.modifiers.new("Mesh to Volume", "MESH_TO_VOLUME")
        modifier.object = sphere
        modifier.resolution_mode = "VOXEL_SIZE"
        modifier.voxel_size = 0.05
        if hasattr(modifier, "use_fill_volume"):  # Blender 3.x; 4.x always fills the interior
            modifier.use_fill_volume = True
            modifier.interior_band_width = 1.0
        objects = volume.layers_from_volume_object(bpy.context, scan, "density", [0.9, 0.1], "Scan")
        self.assertEqual(len(objects), 2)
        self.assertEqual([o.strata.layer_index for o in objects], [0, 1])
        self.assertTrue(all(len(o.data.polygons) > 0 for o in objects))
        self.assertGreaterEqual(objects[0].dimensions.x, objects[1].dimensions.x - 1e-6)

    def test_bad_input_raises_with_a_message(self):
        with self.assertRaises(RuntimeError) as caught:
            bpy.ops.strata.import_volume(filepath=self.mhd, thresholds="")
        self.assertIn("threshold", str(caught.exception))
        with self.assertRaises(RuntimeError) as caught:
            bpy.ops.strata.import_volume(filepath=self.mhd, thresholds="500, 90000")
        self.assertIn("values run from 0 to 3000", str(caught.exception))
        with self.assertRaises(RuntimeError) as caught:
            bpy.ops.strata.import_volume(filepath=self.raw, thresholds="500")
        self.assertIn("Raw Dimensions", str(caught.exception))
        broken = os.path.join(self.folder, "broken.mhd")
        with open(broken, "w", encoding="ascii") as handle:
            handle.write("NDims = 3\nDimSize = 64 64 64\nElementType = MET_USHORT\nElementDataFile = headerless.raw\n")
        with self.assertRaises(RuntimeError) as caught:
            bpy.ops.strata.import_volume(filepath=broken, thresholds="500")
        self.assertIn("truncated", str(caught.exception))
        self.assertEqual(self.layers(), [])



class ImportVdbTest(LayersInAMetreScene, unittest.TestCase):
    """Real .vdb files through Blender's own volume import and Volume to Mesh."""

    @classmethod
    def setUpClass(cls):
        import numpy

        cls.folder = temp_dir("vdb")
        cls.shell = os.path.join(cls.folder, "shell_core.vdb")
        write_vdb(cls.shell, ball_phantom(N, VOXEL, ((R_OUTER, 1000.0), (R_CORE, 3000.0))), VOXEL)
        cls.hollow = os.path.join(cls.folder, "hollow_inclusion.vdb")  # wall 5..8 mm, inclusion 2 mm
        write_vdb(cls.hollow, ball_phantom(N, VOXEL, ((R_OUTER, 1000.0), (5.0, 0.0), (2.0, 3000.0))), VOXEL)
        cls.velocity = os.path.join(cls.folder, "velocity.vdb")
        write_vdb(cls.velocity, numpy.ones((8, 8, 8, 3), numpy.float32), VOXEL, grid_name="velocity", vector=True)
        with open(cls.shell, "rb") as handle:
            data = handle.read()
        cls.truncated = os.path.join(cls.folder, "truncated.vdb")
        with open(cls.truncated, "wb") as handle:
            handle.write(data[: len(data) // 2])
        cls.header_only = os.path.join(cls.folder, "header_only.vdb")
        with open(cls.header_only, "wb") as handle:
            handle.write(data[:300])
        cls.not_vdb = os.path.join(cls.folder, "not_a_volume.vdb")
        with open(cls.not_vdb, "wb") as handle:
            handle.write(b"P3 2 2 255 " * 40)

    def assert_ball(self, obj, radius, units_per_mm, centre_mm):
        """Every vertex within one voxel of the sphere of `radius` mm about `centre_mm`."""
        centre = [c * units_per_mm for c in centre_mm]
        for vertex in obj.data.vertices:
            co = obj.matrix_world @ vertex.co
            distance = math.dist(co, centre) / units_per_mm
            self.assertAlmostEqual(distance, radius, delta=VOXEL, msg=f"{obj.name}: vertex at {tuple(co)}")

    def test_vdb_shell_and_core_give_two_closed_layers_outermost_first_in_metres(self):
        result = bpy.ops.strata.import_volume(filepath=self.shell, thresholds="2000, 500", unit="MM",
                                              max_triangles=0)
        self.assertEqual(result, {"FINISHED"})
        layers = self.layers()
        self.assertEqual(len(layers), 2)
        self.assertEqual([o.strata.layer_index for o in layers], [0, 1])
        self.assertEqual([o["strata_threshold"] for o in layers], [500.0, 2000.0])
        centre = [VOXEL * (N - 1) / 2.0] * 3  # OpenVDB: voxel i's centre at i * voxel size
        for obj, radius in zip(layers, (R_OUTER, R_CORE)):
            self.assertTrue(closed_manifold(obj), obj.name)
            self.assertEqual(components(obj), 1, obj.name)
            self.assert_ball(obj, radius, 0.001, centre)
        self.assertFalse(any(o.type == "VOLUME" and o.visible_get() for o in bpy.context.scene.objects))

    def test_vdb_layers_are_smoothed_and_decimated_to_the_budget_and_stay_closed(self):
        result = bpy.ops.strata.import_volume(filepath=self.shell, thresholds="500, 2000", smooth=3,
                                              max_triangles=1500)
        self.assertEqual(result, {"FINISHED"})
        centre = [VOXEL * (N - 1) / 2.0] * 3
        for obj, radius in zip(self.layers(), (R_OUTER, R_CORE)):
            self.assertLessEqual(len(obj.data.polygons), 1500, obj.name)
            self.assertTrue(all(len(p.vertices) == 3 for p in obj.data.polygons), obj.name)
            self.assertTrue(closed_manifold(obj), obj.name)
            self.assert_ball(obj, radius, 0.001, centre)

    def test_vdb_in_a_millimetre_scene_and_with_an_overriding_voxel_size(self):
        bpy.context.scene.unit_settings.scale_length = 0.001
        bpy.ops.strata.import_volume(filepath=self.shell, thresholds="500 2000", unit="MM")
        outer = self.layers()[0]
        self.assert_ball(outer, R_OUTER, 1.0, [VOXEL * (N - 1) / 2.0] * 3)
        reset_scene()
        bpy.context.scene.unit_settings.scale_length = 1.0
        bpy.ops.strata.import_volume(filepath=self.shell, thresholds="500", unit="CM", voxel_size=(0.1, 0.1, 0.1))
        outer = self.layers()[0]  # 0.1 cm voxels: twice the file's 0.5 (mm), so 16 mm
        self.assert_ball(outer, 2 * R_OUTER, 0.001, [1.0 * (N - 1) / 2.0] * 3)

    def test_vdb_hollow_with_an_inclusion_nests_the_inclusion_inside_the_wall(self):
        result = bpy.ops.strata.import_volume(filepath=self.hollow, thresholds="500, 2000")
        self.assertEqual(result, {"FINISHED"})
        wall, inclusion = self.layers()
        self.assertTrue(closed_manifold(wall) and closed_manifold(inclusion))
        self.assertEqual(components(wall), 3)  # outer wall, cavity wall, the inclusion itself
        self.assertEqual(components(inclusion), 1)
        self.assert_ball(inclusion, 2.0, 0.001, [VOXEL * (N - 1) / 2.0] * 3)
        self.assertAlmostEqual(wall.dimensions.x, 2 * R_OUTER * 0.001, delta=2 * VOXEL * 0.001)

    def test_damaged_vdb_files_are_refused_and_the_scene_is_unchanged(self):
        bpy.ops.mesh.primitive_cube_add()
        before = scene_state()
        for path, words in ((self.truncated, "truncated"), (self.header_only, "truncated"),
                            (self.not_vdb, "not an OpenVDB file")):
            with self.assertRaises(RuntimeError) as caught:
                bpy.ops.strata.import_volume(filepath=path, thresholds="500")
            self.assertIn(words, str(caught.exception), path)
            self.assertEqual(scene_state(), before, path)

    def test_every_truncation_and_header_byte_damage_is_caught_before_blender_reads_the_file(self):
        # Blender 3.4 and 4.5 abort or hang on some truncated .vdb files: the check must catch them all
        with open(self.hollow, "rb") as handle:
            data = handle.read()
        self.assertEqual([g.name for g in vdb_file.read_grids(self.hollow)], ["density"])
        damaged = os.path.join(self.folder, "damaged.vdb")
        for cut in range(0, len(data), 7):
            with open(damaged, "wb") as handle:
                handle.write(data[:cut])
            with self.assertRaises(vdb_file.VdbFileError, msg=f"cut at {cut}"):
                vdb_file.read_grids(damaged)
        for index in range(200):  # header, metadata, descriptor, grid metadata: refused or still well formed
            with open(damaged, "wb") as handle:
                handle.write(data[:index] + bytes([data[index] ^ 0xFF]) + data[index + 1 :])
            try:
                vdb_file.read_grids(damaged)
            except vdb_file.VdbFileError:
                pass

    def test_vdb_without_a_density_grid_is_refused_naming_its_grids(self):
        before = scene_state()
        with self.assertRaises(RuntimeError) as caught:
            bpy.ops.strata.import_volume(filepath=self.velocity, thresholds="0.5")
        self.assertIn("no 'density' grid (it has 'velocity' (vec3s))", str(caught.exception))
        with self.assertRaises(RuntimeError) as caught:
            bpy.ops.strata.import_volume(filepath=self.velocity, thresholds="0.5", grid="velocity")
        self.assertIn("vec3s values", str(caught.exception))
        self.assertEqual(scene_state(), before)

    def test_vdb_threshold_no_voxel_reaches_is_refused_and_the_scene_is_unchanged(self):
        before = scene_state()
        with self.assertRaises(RuntimeError) as caught:
            bpy.ops.strata.import_volume(filepath=self.shell, thresholds="500, 9000")
        self.assertIn("threshold 9000", str(caught.exception))
        self.assertEqual(scene_state(), before)


if __name__ == "__main__":
    unittest.main()

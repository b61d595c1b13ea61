"""strata.import_volume: synthetic phantoms (a shell around a core) as MetaImage and headerless
raw become one closed layer per threshold, outermost first, sized by voxel size and unit;
Blender's own Volume to Mesh path gives layers from a Blender volume; bad input raises."""

import math
import os
import unittest
from array import array

import bmesh
import bpy

from helpers import reset_scene, temp_dir

from strata import _strata, volume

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
    ok = all(e.is_manifold for e in bm.edges) and 2 * len(bm.edges) == 3 * len(bm.faces)
    bm.free()
    return ok


class ImportVolumeTest(unittest.TestCase):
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

    def setUp(self):
        reset_scene()
        bpy.context.scene.unit_settings.scale_length = 1.0

    def layers(self):
        return sorted((o for o in bpy.context.scene.objects if o.type == "MESH" and o.strata.is_layer),
                      key=lambda o: o.strata.layer_index)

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


if __name__ == "__main__":
    unittest.main()

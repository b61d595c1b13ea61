"""Undo in a real window: every Strata operator that changes Blender data pushes an undo step
(``UNDO`` in ``bl_options``), so Ctrl+Z right after it gives back exactly the scene from before
(objects, layer settings, images, materials, the scene's Strata settings and stored reports),
and nothing from before it is lost.

Operators are called with ``undo=True`` (the third argument of a ``bpy.ops`` call): Blender then
pushes a step exactly as for a click, and only for an operator whose type asks for one. Drag
Light, which only a real mouse drives, has its own test (test_drag_light_undo.py)."""

import math
import os
import sys
import tempfile
import unittest
from array import array

import bpy

import viewport_helpers as vh

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
MANIFEST = os.path.join(ROOT, "tests", "data", "manifest_example", "manifest.json")
HEIGHT_MAP = os.path.join(ROOT, "tests", "data", "manifest_example", "textures", "coating_height.png")


def fingerprint():
    """What a user would see change: objects (kind, layer settings, place, mesh size, attributes),
    images, materials (their node count), the scene's Strata settings and stored data."""
    scene = bpy.context.scene
    objects = []
    for obj in bpy.data.objects:
        mesh = obj.data if obj.type == "MESH" else None
        objects.append((obj.name, obj.type, obj.strata.is_layer, obj.strata.layer_index, obj.strata.is_window,
                        tuple(round(c, 4) for c in obj.location), tuple(round(c, 4) for c in obj.scale),
                        len(mesh.vertices) if mesh else -1,
                        tuple(sorted(a.name for a in mesh.attributes)) if mesh else ()))
    settings = {name: str(getattr(scene.strata, name)) for name in scene.strata.bl_rna.properties.keys()
                if name != "rna_type"}
    return {
        "objects": sorted(objects),
        "images": sorted(image.name for image in bpy.data.images),
        "materials": sorted((m.name, len(m.node_tree.nodes) if m.node_tree else 0) for m in bpy.data.materials),
        "settings": settings,
        "stored": sorted((key, str(scene[key])) for key in scene.keys() if key.startswith("strata_")),
    }


def empty_scene():
    for collection in (bpy.data.objects, bpy.data.meshes, bpy.data.materials, bpy.data.images, bpy.data.cameras):
        for item in list(collection):
            collection.remove(item)
    for child in list(bpy.context.scene.collection.children):
        bpy.data.collections.remove(child)


def sample_layers():
    """The sample vessel's layers (Add Sample Artifact makes them), the outer one active."""
    empty_scene()
    bpy.ops.strata.add_sample_artifact(kind="VESSEL")
    meshes = [o for o in bpy.context.scene.objects if o.type == "MESH"]
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj in meshes)
    bpy.context.view_layer.objects.active = meshes[0]
    if not all(o.strata.is_layer for o in meshes):
        bpy.ops.strata.make_layers()


def sample_layers_exported():
    """The sample layers, exported (OBJ only) to a folder that the scene records as its last export's."""
    sample_layers()
    settings = bpy.context.scene.strata
    settings.export_stl = settings.export_3mf = False
    bpy.ops.strata.export_print(directory=export_folder(), quick=True)


def sample_layers_and_camera():
    sample_layers()
    data = bpy.data.cameras.new("Undo Camera")
    camera = bpy.data.objects.new("Undo Camera", data)
    camera.location = (0.0, -3.0, 0.4)
    camera.rotation_euler = (math.radians(85), 0.0, 0.0)
    bpy.context.scene.collection.objects.link(camera)
    bpy.context.scene.camera = camera


def two_loose_cubes():
    empty_scene()
    for size in (2.0, 1.0):
        bpy.ops.mesh.primitive_cube_add(size=size)
    for obj in bpy.context.scene.objects:
        obj.select_set(True)


def rti_file():
    """A small PTM (written by the native writer) whose normals tilt to the left."""
    from strata import _strata

    size = 8
    coefficients, rgb = array("f"), array("f")
    for _y in range(size):
        for _x in range(size):
            coefficients.extend([-0.5, -0.5, 0.0, 0.2, 0.0, 0.99])
            rgb.extend((0.6, 0.5, 0.4))
    path = os.path.join(tempfile.mkdtemp(prefix="strata_undo_"), "tablet.ptm")
    _strata.rti_write(path, {"width": size, "height": size, "basis": "PTM", "color": "LRGB", "terms": 6,
                             "format": "", "coefficients": coefficients, "rgb": rgb})
    return path


def a_plane_layer():
    empty_scene()
    bpy.ops.mesh.primitive_plane_add(size=2.0)
    plane = bpy.context.active_object
    plane.strata.is_layer = True


def a_plane_layer_with_an_rti():
    a_plane_layer()
    bpy.ops.strata.import_rti(filepath=rti_file(), size=16)


def volume_file():
    from strata import _strata

    n, voxel = 24, 0.5
    c = (n - 1) / 2.0
    values = array("f", (1000.0 if voxel * math.sqrt((x - c) ** 2 + (y - c) ** 2 + (z - c) ** 2) <= 4.0 else 0.0
                         for z in range(n) for y in range(n) for x in range(n)))
    path = os.path.join(tempfile.mkdtemp(prefix="strata_undo_"), "ball.mhd")
    _strata.volume_write_metaimage(path, values, (n, n, n), spacing=(voxel, voxel, voxel), voxel_type="UINT16")
    return path


def export_folder():
    return os.path.join(tempfile.mkdtemp(prefix="strata_undo_"), "print")


# (operator idname, set-up, keyword arguments: a function of nothing, so files are made when needed)
CASES = (
    ("add_sample_artifact", empty_scene, lambda: {"kind": "VESSEL"}),
    ("make_layers", two_loose_cubes, dict),
    ("move_layer", sample_layers, lambda: {"direction": "INWARD"}),
    ("add_window", sample_layers, dict),
    ("validate_layers", sample_layers, dict),
    ("render_layer_view", sample_layers_and_camera, lambda: {"width": 32, "height": 32, "use_camera": True}),
    ("export_print", sample_layers, lambda: {"directory": export_folder(), "quick": True}),
    ("preview_print", sample_layers_exported, dict),
    ("import_artifact", empty_scene, lambda: {"filepath": MANIFEST}),
    ("height_to_normal", a_plane_layer, lambda: {"filepath": HEIGHT_MAP}),
    ("import_rti", a_plane_layer, lambda: {"filepath": rti_file(), "size": 16}),
    ("rti_relight_preview", a_plane_layer_with_an_rti, dict),
    ("import_volume", empty_scene, lambda: {"filepath": volume_file(), "thresholds": "500"}),
)


class UndoTest(unittest.TestCase):
    def context(self):
        window, area, region = vh.view3d_area()
        return bpy.context.temp_override(window=window, area=area, region=region)

    def check_undo(self, idname, set_up, arguments):
        with self.context():
            set_up()
            bpy.ops.ed.undo_push(message=f"before {idname}")
            before = fingerprint()
            operator = getattr(bpy.ops.strata, idname)
            self.assertEqual(operator("EXEC_DEFAULT", True, **arguments()), {"FINISHED"})
            after = fingerprint()
            self.assertNotEqual(after, before, f"{idname} changed nothing a user would see")
            bpy.ops.ed.undo()
            self.assertEqual(fingerprint(), before, f"Ctrl+Z after {idname} does not give back the scene")

    def test_every_operator_that_changes_data_asks_for_undo(self):
        for idname, _set_up, _arguments in CASES:
            cls = getattr(bpy.types, f"STRATA_OT_{idname}")
            self.assertIn("UNDO", cls.bl_options, idname)


def _add_case(idname, set_up, arguments):
    def test(self):
        self.check_undo(idname, set_up, arguments)

    test.__name__ = f"test_undo_after_{idname}_gives_back_the_scene"
    setattr(UndoTest, test.__name__, test)


for _case in CASES:
    _add_case(*_case)

if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1])

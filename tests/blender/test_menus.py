"""File ▸ Import and File ▸ Export list Strata's importers and exporter as Blender's own do, and
an importer that cannot run says why instead of failing after its file browser."""

import unittest

import bpy

import helpers


class _Layout:
    """Records what a menu's draw function puts in the menu."""

    def __init__(self):
        self.entries = []

    def operator(self, idname, text="", **_options):
        self.entries.append((idname, text))
        return type("Properties", (), {})()


def strata_entries(menu):
    """(operator idname, label) of every Strata entry that ``menu`` draws."""
    holder = type("Menu", (), {})()
    holder.layout = _Layout()
    for draw in getattr(getattr(bpy.types, menu).draw, "_draw_funcs", ()):
        if "strata" in draw.__module__.split("."):  # "strata", or "bl_ext.<repo>.strata" as an extension
            draw(holder, bpy.context)
    return holder.layout.entries


class FileMenusTest(unittest.TestCase):
    def test_file_import_lists_the_manifest_the_rti_and_the_ct_volume(self):
        entries = dict(strata_entries("TOPBAR_MT_file_import"))
        self.assertEqual(sorted(entries), ["strata.import_artifact", "strata.import_rti", "strata.import_volume"])
        self.assertIn("Strata RTI", entries["strata.import_rti"])

    def test_file_export_lists_the_transparent_print(self):
        self.assertEqual([idname for idname, _ in strata_entries("TOPBAR_MT_file_export")], ["strata.export_print"])

    def test_rti_import_without_an_active_mesh_says_what_to_select(self):
        helpers.reset_scene()
        with self.assertRaises(RuntimeError) as caught:
            bpy.ops.strata.import_rti(filepath="tablet.ptm")
        self.assertIn("Pick the layer to attach the RTI to", str(caught.exception))

    def test_the_export_in_the_background_writes_at_once_without_a_browser(self):
        helpers.reset_scene()
        helpers.add_cube("Outer", size=2.0, layer_index=0)
        folder = helpers.temp_dir("menus")
        self.assertEqual(bpy.ops.strata.export_print("INVOKE_DEFAULT", directory=folder), {"FINISHED"})
        self.assertEqual(bpy.context.scene.strata.last_export_dir, folder)


if __name__ == "__main__":
    unittest.main()

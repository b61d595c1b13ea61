# SPDX-License-Identifier: GPL-3.0-or-later
"""Strata: see inside layered cultural-heritage artifacts, browse their aging, and export
colour 3D-print files with transparent windows into the inner layers."""

bl_info = {
    "name": "Strata",
    "author": "Strata developers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "3D View > Sidebar > Strata",
    "description": "Multi-layer view of nested material layers and transparent print export",
    "category": "3D View",
}

# Every submodule, each after the ones it imports. A script reload (Reload Scripts, or the add-on
# disabled and enabled again) re-runs all of them in this order, so none keeps a reference to an
# old copy of another (tests/blender/test_addon.py checks that the list is complete).
SUBMODULES = ("layers", "manifest", "materials", "registration", "unavailable", "rti_light", "gpu_shaders", "vdb_file",
              "measure", "jobs", "bridge", "properties", "aging", "validation", "operators", "sample", "rti", "measure_ops",
              "viewport", "ui", "render", "export", "section", "importer", "volume", "cli")

if "bpy" in locals():  # a script reload: this package's namespace still holds the old submodules
    import importlib

    for _name in SUBMODULES:
        if _name in locals():
            importlib.reload(locals()[_name])

import bpy  # noqa: E402

# The compiled core loads first: where it cannot (another platform, a Python older than 3.11, a
# missing library), only unavailable.py registers, a panel that says what is wrong and what to do
try:
    from . import _strata  # noqa: E402, F401
except (ImportError, OSError) as _core_error:
    from . import unavailable  # noqa: E402

    unavailable.note_failure(_core_error)
    _modules = (unavailable,)
else:
    from . import bridge, layers, materials, operators, properties, sample, ui, viewport  # noqa: E402
    from . import aging, export, importer, manifest, render, validation  # noqa: E402
    from . import cli, measure, measure_ops, rti, section, volume  # noqa: E402

    _modules = (properties, operators, sample, viewport, ui, aging, importer, validation, export, section, render,
                rti, volume, cli, measure_ops)


def register():
    for module in _modules:
        module.register()


def unregister():
    for module in reversed(_modules):
        module.unregister()

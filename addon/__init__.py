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

# Every submodule, each after the ones it imports (a package after its own modules). A script
# reload (Reload Scripts, or the add-on disabled and enabled again) re-runs all of them in this
# order, so none keeps a reference to an old copy of another (tests/blender/test_addon.py checks
# that the list is complete). pure/ holds the modules that never import bpy.
SUBMODULES = ("pure", "pure.layers", "pure.manifest", "pure.materials", "pure.rti_light", "pure.vdb_file",
              "pure.measure", "registration", "unavailable", "jobs", "bridge", "properties", "aging", "validation",
              "operators", "sample", "rti", "measure_ops", "gather", "export", "section", "viewport.shaders",
              "viewport.local_view", "viewport.gpu_view", "viewport.cpu_view", "viewport.draw", "viewport", "ui",
              "render", "importer", "volume", "cli")

if "bpy" in locals():  # a script reload: the old submodules are still in sys.modules
    import importlib
    import sys

    for _name in SUBMODULES:
        _module = sys.modules.get(f"{__name__}.{_name}")
        if _module is not None:
            importlib.reload(_module)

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
    from . import aging, bridge, cli, export, gather, importer, measure_ops, operators, properties  # noqa: E402
    from . import render, rti, sample, section, ui, validation, viewport, volume  # noqa: E402

    _modules = (properties, operators, sample, gather, viewport, ui, aging, importer, validation, export, section,
                render, rti, volume, cli, measure_ops)


def register():
    for module in _modules:
        module.register()


def unregister():
    for module in reversed(_modules):
        module.unregister()

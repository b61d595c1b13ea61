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

if "bpy" in locals():  # script reload: reload submodules in dependency order
    import importlib

    for _name in ("layers", "properties", "bridge", "materials", "operators", "sample", "gpu_shaders", "viewport", "ui"):
        if _name in locals():
            importlib.reload(locals()[_name])

import bpy  # noqa: E402

from . import bridge, layers, materials, operators, properties, sample, ui, viewport  # noqa: E402
from . import aging, export, importer, manifest, render, validation  # noqa: E402
from . import cli, rti, section, volume  # noqa: E402

_modules = (properties, operators, sample, viewport, ui, aging, importer, validation, export, section, render, rti, volume,
            cli)


def register():
    for module in _modules:
        module.register()


def unregister():
    for module in reversed(_modules):
        module.unregister()

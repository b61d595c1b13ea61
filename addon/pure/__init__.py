# SPDX-License-Identifier: GPL-3.0-or-later
"""The add-on's pure Python: the modules that never import ``bpy`` (layer order, tints and the
weight rule; the manifest reader; material and image reading rules; RTI light geometry; the VDB
header check; Measure's statistics and pictures). Plain Python tests import them without
Blender, and tests/python/test_pure_modules.py fails if one of them imports ``bpy``."""

"""The add-on's pure/ package holds exactly the modules that work without Blender: each is imported
here by plain Python with Blender's modules made unimportable, and none names one of them in an
import statement (not even inside a function, where a plain import test would not reach)."""

import ast
import importlib.abc
import importlib.util
import os
import sys
import unittest

BLENDER_MODULES = {"bpy", "bpy_extras", "bmesh", "gpu", "gpu_extras", "mathutils", "bl_math", "blf", "aud", "idprop"}
ADDON_PURE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "addon", "pure")


class _RefuseBlender(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLENDER_MODULES:
            raise ImportError(f"a pure module imported {name}")
        return None


def _module_files():
    return sorted(n for n in os.listdir(ADDON_PURE) if n.endswith(".py") and n != "__init__.py")


class PureModulesTest(unittest.TestCase):
    def test_the_package_holds_the_bpy_free_modules(self):
        self.assertEqual(_module_files(), ["layers.py", "manifest.py", "materials.py", "measure.py",
                                           "rti_light.py", "vdb_file.py"])

    def test_no_pure_module_names_a_blender_module_in_any_import(self):
        for name in _module_files() + ["__init__.py"]:
            tree = ast.parse(open(os.path.join(ADDON_PURE, name)).read(), name)
            for node in ast.walk(tree):
                if isinstance(node, ast.Import):
                    imported = [alias.name for alias in node.names]
                elif isinstance(node, ast.ImportFrom):
                    imported = [node.module or ""]
                    self.assertEqual(node.level, 0, f"{name}:{node.lineno} imports from the add-on package")
                else:
                    continue
                for module in imported:
                    self.assertNotIn(module.split(".")[0], BLENDER_MODULES, f"{name}:{node.lineno} imports {module}")

    def test_each_pure_module_imports_and_runs_without_blender(self):
        blocker = _RefuseBlender()
        sys.meta_path.insert(0, blocker)
        try:
            for name in _module_files():
                spec = importlib.util.spec_from_file_location(f"strata_pure_check.{name[:-3]}",
                                                              os.path.join(ADDON_PURE, name))
                module = importlib.util.module_from_spec(spec)
                spec.loader.exec_module(module)
                self.assertTrue([v for k, v in vars(module).items() if callable(v) and not k.startswith("_")], name)
        finally:
            sys.meta_path.remove(blocker)
        # and the rule is worth a test: what a pure module must not do is refused here
        sys.meta_path.insert(0, blocker)
        try:
            with self.assertRaises(ImportError):
                importlib.import_module("mathutils")
        finally:
            sys.meta_path.remove(blocker)


if __name__ == "__main__":
    unittest.main()

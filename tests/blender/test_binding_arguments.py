"""The binding's one way of reading arguments (native/python/arguments.hpp), checked across every
entry point a script calls: NaN is refused in every number, every path takes an os.PathLike,
every message starts with the argument's path as the script wrote it, and the test-only entry
points are gone from the public module."""

import array
import math
import os
import pathlib
import shutil
import unittest

from helpers import temp_dir
from strata import _strata

IDENTITY = [1.0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 1.0]


def f32(*values):
    return array.array("f", values)


def i32(*values):
    return array.array("i", values)


TRIANGLE = {"positions": f32(0, 0, 0, 1, 0, 0, 0, 1, 0), "tri_vertices": i32(0, 1, 2)}


def cube_mesh():
    p = f32(*[c for v in [(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)] for c in v])
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return {"positions": p, "tri_vertices": i32(*[i for a, b, c, d in quads for i in (a, b, c, a, c, d)])}


def uv_cube_mesh():
    """cube_mesh() with one UV per triangle corner (each face a unit square)."""
    mesh = cube_mesh()
    corners = len(mesh["tri_vertices"])
    square = [(0, 0), (1, 0), (1, 1), (0, 0), (1, 1), (0, 1)]
    mesh["tri_loops"] = i32(*range(corners))
    mesh["loop_uvs"] = f32(*[c for i in range(corners) for c in square[i % 6]])
    return mesh


class ArgumentRulesTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.folder = temp_dir("arguments")
        # a real RTI to pass around: a 4 x 4 LRGB PTM written by the binding itself
        cls.rti = {"width": 4, "height": 4, "basis": "PTM", "color": "LRGB", "terms": 6, "format": "test",
                   "coefficients": f32(*([0.0, 0.0, 0.0, 0.0, 0.0, 0.5] * 16)), "rgb": f32(*([0.5] * 48))}
        cls.ptm = os.path.join(cls.folder, "small.ptm")
        _strata.rti_write(cls.ptm, cls.rti, kind="PTM")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.folder, ignore_errors=True)

    def assert_refused(self, call, message_start):
        with self.assertRaises(_strata.Error) as caught:
            call()
        self.assertTrue(str(caught.exception).startswith(message_start),
                        f"{str(caught.exception)!r} does not start with {message_start!r}")
        return str(caught.exception)

    def test_nan_is_refused_in_every_number_argument(self):
        nan = math.nan
        render = lambda **kw: _strata.render([{"mesh": TRIANGLE}], IDENTITY, IDENTITY, 4, 4, **kw)
        cases = [
            (lambda: render(v_alpha=nan), "v_alpha: must be a finite number"),
            (lambda: render(blend_opacity=nan), "blend_opacity: must be a finite number"),
            (lambda: _strata.render([{"mesh": TRIANGLE, "tint_strength": nan}], IDENTITY, IDENTITY, 4, 4),
             "layers[0].tint_strength: must be a finite number"),
            (lambda: _strata.render([{"mesh": TRIANGLE, "materials": [{"roughness_factor": nan}]}], IDENTITY,
                                    IDENTITY, 4, 4), "layers[0].materials[0].roughness_factor: must be a finite number"),
            (lambda: _strata.export_print([{"mesh": cube_mesh()}], [], self.folder + "/x", inset=nan),
             "inset: must be a finite number"),
            (lambda: _strata.rti_relight(self.rti, kd=nan), "kd: must be a finite number"),
            (lambda: _strata.rti_relight(self.rti, light=(0, nan, 1)), "light[1]: must be a finite number"),
            (lambda: _strata.height_to_normal(f32(0, 0, 0, 1), 1, 1, size_u=nan, size_v=1.0),
             "size_u: must be a finite number"),
            (lambda: _strata.validate_layers([cube_mesh()], time_budget=nan), "time_budget: must be a finite number"),
            (lambda: _strata.volume_write_metaimage(self.folder + "/v.mhd", f32(0), (1, 1, 1), spacing=(1, nan, 1)),
             "spacing[1]: must be a finite number"),
            (lambda: _strata.prepare_mesh(f32(0, 0, 0), i32(0, 0, 0), i32(0), i32(3), matrix=[nan] * 16),
             "matrix[0]: must be a finite number"),
        ]
        for call, start in cases:
            with self.subTest(start=start):
                self.assertIn("got nan", self.assert_refused(call, start))

    def test_every_path_argument_takes_an_os_pathlike(self):
        folder = pathlib.Path(self.folder)
        rti = _strata.rti_read(pathlib.Path(self.ptm))
        self.assertEqual((rti["width"], rti["basis"]), (4, "PTM"))
        _strata.rti_write(folder / "copy.ptm", rti, kind="PTM")
        self.assertTrue((folder / "copy.ptm").is_file())
        _strata.write_render(folder / "pixels.png", f32(1, 0, 0, 1), 1, 1)
        self.assertTrue((folder / "pixels.png").is_file())
        normal = _strata.height_file_to_normal(folder / "pixels.png", size_u=1.0, size_v=1.0)
        self.assertEqual(normal["width"], 1)
        _strata.volume_write_metaimage(folder / "cube.mhd", f32(*([0.0] * 27)), (3, 3, 3))
        self.assertTrue((folder / "cube.mhd").is_file())
        report = _strata.export_print([{"name": "Cube", "mesh": uv_cube_mesh(), "base_color": folder / "pixels.png"}],
                                      [], folder / "print")
        self.assertIn("report.json", report["files"])
        self.assertTrue((folder / "print" / "report.json").is_file())

    def test_paths_of_another_type_are_refused_naming_the_argument(self):
        self.assert_refused(lambda: _strata.rti_read(42), "path: must be a path (str or os.PathLike), got an int")
        self.assert_refused(lambda: _strata.write_render(None, f32(0, 0, 0, 1), 1, 1), "filepath: must be a path")

    def test_messages_name_the_argument_by_its_path(self):
        mesh_without_positions = {"tri_vertices": i32(0, 1, 2)}
        cases = [
            (lambda: _strata.render([{"mesh": TRIANGLE}, {"name": "Core", "mesh": mesh_without_positions}],
                                    IDENTITY, IDENTITY, 4, 4), "layers[1] ('Core').mesh.positions: is required"),
            (lambda: _strata.render([{"name": "Paint", "mesh": TRIANGLE, "materials": [{"base_color_factor": (1, 2)}]}],
                                    IDENTITY, IDENTITY, 4, 4),
             "layers[0] ('Paint').materials[0].base_color_factor: must be a sequence of 3 or 4 finite numbers, got 2"),
            (lambda: _strata.render([{"mesh": TRIANGLE, "colour": 1}], IDENTITY, IDENTITY, 4, 4),
             "layers[0]: unknown key 'colour' (expected mesh, materials"),
            (lambda: _strata.render([{"mesh": TRIANGLE}], IDENTITY, IDENTITY, 4, 4, shading="FLAT"),
             "shading: must be one of 'GEOMETRY', 'NORMAL', 'PBR', got 'FLAT'"),
            (lambda: _strata.export_print([{"name": "Coating", "mesh": {"positions": "abc", "tri_vertices": i32()}}],
                                          [], self.folder + "/x"), "layers[0] ('Coating').mesh.positions: must be a buffer"),
            (lambda: _strata.export_print([{"mesh": cube_mesh()}], [{"name": "Front"}], self.folder + "/x"),
             "windows[0].matrix: is required"),
            (lambda: _strata.validate_layers([cube_mesh(), {"positions": f32(0, 0, 0)}]),
             "layers[1].tri_vertices: is required"),
            (lambda: _strata.rti_relight({k: v for k, v in self.rti.items() if k != "terms"}), "rti.terms: is required"),
            (lambda: _strata.volume_layers(self.folder, [0.5], raw_dimensions=(4, 0, 4)),
             "raw_dimensions[1]: must be a whole number from 1 to 65536, got 0"),
            (lambda: _strata.render([{"mesh": TRIANGLE}], IDENTITY, IDENTITY, 4, 4, threads=-1),
             "threads: must be a whole number from 0 to 1024, got -1"),
            (lambda: _strata.render([{"mesh": TRIANGLE, "materials": [{"metallic_channel": 4}]}], IDENTITY,
                                    IDENTITY, 4, 4), "layers[0].materials[0].metallic_channel: must be a whole number from 0 to 3"),
        ]
        for call, start in cases:
            with self.subTest(start=start):
                self.assert_refused(call, start)
        self.assertFalse(os.path.exists(self.folder + "/x"), "a refused export left a folder")

    def test_matrices_are_read_the_same_way_everywhere(self):
        rows = [IDENTITY[i:i + 4] for i in range(0, 16, 4)]
        flat = _strata.render([{"mesh": TRIANGLE}], IDENTITY, IDENTITY, 4, 4)
        nested = _strata.render([{"mesh": TRIANGLE}], rows, rows, 4, 4)
        buffered = _strata.render([{"mesh": TRIANGLE}], f32(*IDENTITY), f32(*IDENTITY), 4, 4)
        self.assertEqual(bytes(flat["pixels"]), bytes(nested["pixels"]))
        self.assertEqual(bytes(flat["pixels"]), bytes(buffered["pixels"]))
        prepared = [_strata.prepare_mesh(f32(0, 0, 0, 1, 0, 0, 0, 1, 0), i32(0, 1, 2), i32(0), i32(3), matrix=m)
                    for m in (IDENTITY, rows, f32(*IDENTITY))]
        self.assertEqual(len({bytes(p["positions"]) for p in prepared}), 1)
        for bad in ([1.0] * 15, [[1.0] * 4] * 3, "matrix"):
            with self.subTest(bad=bad):
                self.assert_refused(lambda: _strata.render([{"mesh": TRIANGLE}], bad, IDENTITY, 4, 4), "view_matrix")

    def test_test_only_entry_points_are_not_public(self):
        for name in ("clip_mesh", "rewrite_texture"):
            self.assertFalse(hasattr(_strata, name), name)


if __name__ == "__main__":
    unittest.main()

"""Running out of memory never kills the process: every heavy entry point of the native module,
run in a subprocess whose address space is capped (RLIMIT_AS) a little or a lot above what it
already holds, either finishes or raises strata.Error; it never aborts. Inside Blender an abort
(an exception escaping a worker thread, std::terminate, exit status 134) would take the user's
unsaved scene with it.

Each child builds its inputs first, then caps its own address space at what it holds plus a
headroom from the sweep, then makes the one call. The sweep goes from headrooms where the call
cannot succeed to ones where it must, so the test also checks that both outcomes were seen.
"""

import json
import os
import subprocess
import sys
import tempfile
import unittest

BUILD = os.environ.get("STRATA_BUILD_DIR", os.path.join(os.path.dirname(__file__), "..", "..", "build"))
HEADROOM_MB = (4, 24, 64, 160, 400, 1000, 4000)

CHILD = r'''
import itertools, json, math, os, resource, sys, tempfile
from array import array
sys.path.insert(0, sys.argv[1])
import _strata

entry, headroom_mb, workdir = sys.argv[2], int(sys.argv[3]), sys.argv[4]
IDENTITY = [1.0 if i % 5 == 0 else 0.0 for i in range(16)]

def plates(detail):
    layers = []
    for index in range(3):
        p = _strata.sample_plate(index, detail=detail)
        sizes = list(p["face_sizes"])
        starts = array("i", itertools.accumulate([0] + sizes[:-1]))
        layers.append(_strata.prepare_mesh(p["positions"], p["loop_vertices"], starts, array("i", sizes)))
    return layers

def stacked_quads(layer, count):
    positions, tris = array("f"), array("i")
    for q in range(count):
        z = -0.1 - 0.8 * (layer * count + q) / (3 * count)
        base = len(positions) // 3
        positions.extend([-1, -1, z, 1, -1, z, 1, 1, z, -1, 1, z])
        tris.extend([base, base + 1, base + 2, base, base + 2, base + 3])
    return {"positions": positions, "tri_vertices": tris}

def ortho():
    # looks down -z; depth range [-1, 1] maps to the near and far planes
    return [1.0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, -1.0, 0, 0, 0, 0, 1.0]

if entry == "render_per_layer":
    layers = [{"mesh": m} for m in plates(2)]
    scale = 1.0 / max(abs(v) for v in layers[0]["mesh"]["positions"])
    view = [scale, 0, 0, 0, 0, scale, 0, 0, 0, 0, scale, 0, 0, 0, 0, 1]
    call = lambda: _strata.render(layers, view, ortho(), 1024, 1024, path="PER_LAYER")
elif entry == "render_abuffer":
    layers = [{"mesh": stacked_quads(l, 100)} for l in range(3)]
    call = lambda: _strata.render(layers, IDENTITY, ortho(), 1024, 1024, path="ABUFFER")
elif entry == "export":
    meshes = plates(1)
    layers = [{"name": f"plate{i}", "mesh": m} for i, m in enumerate(meshes)]
    window = [0.05, 0, 0, 0, 0, 0.05, 0, 0, 0, 0, 0.05, 0, 0, 0, 0, 1]
    call = lambda: _strata.export_print(layers, [window], os.path.join(workdir, "print"), require_closed=False)
elif entry == "validate":
    meshes = plates(1)
    call = lambda: _strata.validate_layers(meshes)
elif entry == "rti_normals":
    size = 1024
    coefficients = array("f", [-0.5, -0.5, 0.0, 0.1, 0.2, 0.9]) * (size * size)
    rgb = array("f", [0.5, 0.4, 0.3]) * (size * size)
    rti = {"width": size, "height": size, "basis": "PTM", "color": "LRGB", "terms": 6, "format": "",
           "coefficients": coefficients, "rgb": rgb}
    call = lambda: _strata.rti_relight(rti, mode="NORMALS")
elif entry == "volume":
    n = 96
    values = array("f", (1.0 if (x - n / 2) ** 2 + (y - n / 2) ** 2 + (z - n / 2) ** 2 < (n / 3) ** 2 else 0.0
                         for z in range(n) for y in range(n) for x in range(n)))
    path = os.path.join(workdir, "sphere.mhd")
    _strata.volume_write_metaimage(path, values, (n, n, n))
    call = lambda: _strata.volume_layers(path, [0.5], smooth=2)
elif entry == "measure":
    outer, inner, _core = plates(1)
    call = lambda: (_strata.measure_thickness(outer, inner), _strata.measure_change(inner, outer))
else:
    raise SystemExit("unknown entry " + entry)

with open("/proc/self/status") as status:
    held = next(int(line.split()[1]) * 1024 for line in status if line.startswith("VmSize:"))
limit = held + headroom_mb * 1024 * 1024
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
try:
    call()
except _strata.Error as error:
    print(json.dumps({"outcome": "raised", "message": str(error)}))
    sys.exit(3)
except MemoryError as error:  # Python itself could not build the result: a clean raise too
    print(json.dumps({"outcome": "raised", "message": "MemoryError " + str(error)}))
    sys.exit(3)
print(json.dumps({"outcome": "finished"}))
'''


class MemoryLimitTest(unittest.TestCase):
    def sweep(self, entry):
        module_dir = os.path.join(os.path.abspath(BUILD), "strata")
        outcomes = []
        for headroom in HEADROOM_MB:
            with tempfile.TemporaryDirectory() as workdir:
                run = subprocess.run([sys.executable, "-c", CHILD, module_dir, entry, str(headroom), workdir],
                                     capture_output=True, text=True, timeout=300)
                where = f"{entry} with {headroom} MB of headroom"
                self.assertIn(run.returncode, (0, 3),
                              f"{where} died (exit status {run.returncode}):\n{run.stderr[-2000:]}")
                result = json.loads(run.stdout.strip().splitlines()[-1])
                outcomes.append(result["outcome"])
                if result["outcome"] == "raised":
                    message = result["message"]
                    self.assertNotIn("Resource temporarily unavailable", message, where)
                    self.assertRegex(message, r"out of memory|MemoryError", where)
                    if entry == "export":  # all or nothing: a failed export leaves no file behind
                        folder = os.path.join(workdir, "print")
                        left = os.listdir(folder) if os.path.isdir(folder) else []
                        self.assertEqual(left, [], f"{where} left files behind")
        self.assertIn("finished", outcomes, f"{entry} never finished, even with {HEADROOM_MB[-1]} MB of headroom")
        self.assertIn("raised", outcomes, f"{entry} never ran out of memory: the sweep does not test anything")

    def test_render_per_layer_finishes_or_raises_under_any_memory_limit(self):
        self.sweep("render_per_layer")

    def test_render_abuffer_finishes_or_raises_under_any_memory_limit(self):
        self.sweep("render_abuffer")

    def test_print_export_finishes_or_raises_under_any_memory_limit_and_leaves_no_partial_file(self):
        self.sweep("export")

    def test_validation_finishes_or_raises_under_any_memory_limit(self):
        self.sweep("validate")

    def test_rti_normals_finish_or_raise_under_any_memory_limit(self):
        self.sweep("rti_normals")

    def test_volume_mesher_finishes_or_raises_under_any_memory_limit(self):
        self.sweep("volume")

    def test_measures_finish_or_raise_under_any_memory_limit(self):
        self.sweep("measure")


if __name__ == "__main__":
    unittest.main()

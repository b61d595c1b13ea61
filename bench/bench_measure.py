"""Measure (issue 20): both measures on the sample three plates, with CloudCompare's and
pymeshlab's cloud-to-mesh distances on the same meshes as peers in the same run.

    python3 bench/bench_measure.py [--build build] [--detail 2] [--repeat 5] \\
        [--cloudcompare CloudCompare] [--pymeshlab-python PYTHON]
    python3 bench/bench_measure.py --build build --baseline OLD_BUILD [--rounds 3] [--repeat 3]

Runs in plain CPython 3.11 (the staged module _strata, no Blender). Pairs: plate 0 over plate 1
and plate 1 over plate 2 (detail 2: 248,160 triangles per plate, 744,480 in all). Strata's time
is the median of --repeat runs of one call per pair, the tree built in each call. The peers get
each pair's outer vertices as a point cloud and the inner plate as a mesh (binary PLY written
here, their loading included in the wall time; CloudCompare's own log gives its computing time);
their signed values are compared vertex by vertex with Strata's change: within CloudCompare's
reported precision, and where not, whose distance is the smaller (a nearer point of the surface
found). The same comparison with CloudCompare on nested icospheres (well-shaped triangles). A
peer that is not installed is reported as skipped (BENCHMARKS.md says how to install them).
Both pairs are one call (measure_thickness_pairs, measure_change_pairs: the pairs' trees built
side by side) where the module has it. With --baseline, Strata alone: this build against another
build folder (e.g. an older commit's), in child processes interleaved round by round.
"""

import argparse
import json
import math
import os
import re
import resource
import shutil
import statistics
import struct
import subprocess
import sys
import tempfile
import time
from array import array


def load_strata(build):
    sys.path.insert(0, os.path.join(os.path.abspath(build), "strata"))
    import _strata

    return _strata


def plate(_strata, layer, detail):
    poly = _strata.sample_plate(layer, detail)
    sizes = poly["face_sizes"]
    starts = array("i", [0]) * len(sizes)
    total = 0
    for i, size in enumerate(sizes):
        starts[i] = total
        total += size
    mesh = _strata.prepare_mesh(poly["positions"], poly["loop_vertices"], starts, sizes, normals=False)
    return mesh


def icosphere(_strata, radius, subdivisions, turn):
    """A sphere of well-shaped triangles (a subdivided icosahedron), turned by ``turn`` radians
    about a tilted axis so that two of them do not share vertex directions."""
    t = (1.0 + 5.0 ** 0.5) / 2.0
    points = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
              (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
             (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11),
             (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    points = [tuple(c / (x * x + y * y + z * z) ** 0.5 for c in (x, y, z)) for x, y, z in points]
    for _ in range(subdivisions):
        middle, refined = {}, []

        def half(a, b):
            key = (min(a, b), max(a, b))
            if key not in middle:
                m = [(points[a][k] + points[b][k]) / 2 for k in range(3)]
                length = sum(c * c for c in m) ** 0.5
                points.append(tuple(c / length for c in m))
                middle[key] = len(points) - 1
            return middle[key]

        for a, b, c in faces:
            ab, bc, ca = half(a, b), half(b, c), half(c, a)
            refined += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = refined
    cos, sin = math.cos(turn), math.sin(turn)
    positions = array("f")
    for x, y, z in points:  # turned about x, then about z
        y, z = cos * y - sin * z, sin * y + cos * z
        x, y = cos * x - sin * y, sin * x + cos * y
        positions.extend((radius * x, radius * y, radius * z))
    loops = array("i", [v for face in faces for v in face])
    return _strata.prepare_mesh(positions, loops, array("i", range(0, len(loops), 3)), array("i", [3]) * len(faces),
                                normals=False)


def write_ply(path, positions, triangles=None):
    """Binary little-endian PLY: float vertices, optionally int triangles."""
    count = len(positions) // 3
    header = ["ply", "format binary_little_endian 1.0", f"element vertex {count}",
              "property float x", "property float y", "property float z"]
    if triangles is not None:
        header += [f"element face {len(triangles) // 3}", "property list uchar int vertex_indices"]
    header.append("end_header")
    with open(path, "wb") as handle:
        handle.write(("\n".join(header) + "\n").encode("ascii"))
        handle.write(positions.tobytes())
        if triangles is not None:
            face = struct.Struct("<Biii")
            handle.write(b"".join(face.pack(3, triangles[i], triangles[i + 1], triangles[i + 2])
                                  for i in range(0, len(triangles), 3)))


def cpu_seconds(who=resource.RUSAGE_SELF):
    usage = resource.getrusage(who)
    return usage.ru_utime + usage.ru_stime


def timed(function, repeat):
    """(median wall, min wall, median CPU seconds of all threads, last result) of ``repeat`` calls:
    on a shared machine the CPU time does not depend on the load, the wall time does."""
    times, cpu, result = [], [], None
    for _ in range(repeat):
        started, started_cpu = time.perf_counter(), cpu_seconds()
        result = function()
        times.append(time.perf_counter() - started)
        cpu.append(cpu_seconds() - started_cpu)
    return statistics.median(times), min(times), statistics.median(cpu), result


def compare(ours, theirs, absolute):
    """(max |difference|, how many compared) of two value lists, NaNs skipped."""
    worst, n = 0.0, 0
    for a, b in zip(ours, theirs):
        if a != a or b != b:
            continue
        if absolute:
            b = abs(b)
        worst = max(worst, abs(a - b))
        n += 1
    return worst, n


def relative(ours, theirs):
    """max |a - b| / max(|a|, |b|) over values that are not both (near) zero, NaNs skipped."""
    worst = 0.0
    for a, b in zip(ours, theirs):
        if a != a or b != b:
            continue
        scale = max(abs(a), abs(b))
        if scale > 1e-9:
            worst = max(worst, abs(a - b) / scale)
    return worst


def agreement(ours, theirs, tolerance):
    """Signed values of Strata and a peer: (how many agree within ``tolerance``, the largest
    difference among those, how many where Strata's distance is the smaller one by more, how many
    where the peer's is). A smaller distance is a point of the surface nearer than the other found."""
    agree, worst, strata_nearer, peer_nearer = 0, 0.0, 0, 0
    for a, b in zip(ours, theirs):
        d = abs(a - b)
        if d <= tolerance:
            agree += 1
            worst = max(worst, d)
        elif abs(a) < abs(b):
            strata_nearer += 1
        else:
            peer_nearer += 1
    return agree, worst, strata_nearer, peer_nearer


def cloudcompare_tolerance(*meshes):
    """CloudCompare's reported precision here: the 8 decimals it writes (-PREC 8) plus the float32
    spacing of its coordinates (it computes in float) at the largest coordinate."""
    largest = max(max(abs(c) for c in mesh["positions"]) for mesh in meshes)
    return 1e-8 + largest * 2.0 ** -23


def cloudcompare(program, folder, cloud, mesh):
    """CloudCompare's -C2M_DIST of cloud to mesh: (wall seconds, computing seconds from its log or
    None, its own total from its log or None, signed values in vertex order, command)."""
    log = os.path.join(folder, "cc.log")
    out = os.path.join(folder, "cc_out.asc")
    command = [program, "-SILENT", "-LOG_FILE", log, "-AUTO_SAVE", "OFF", "-O", cloud, "-O", mesh, "-C2M_DIST",
               "-C_EXPORT_FMT", "ASC", "-PREC", "8", "-SAVE_CLOUDS", "FILE", out]
    # CloudCompare's Qt wants a display even when silent: the offscreen platform needs none
    environment = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    started = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=600,
                   env=environment)
    wall = time.perf_counter() - started
    with open(log, errors="replace") as handle:
        text = handle.read()
    # its octree's approximate pass, then the exact distances
    times = re.findall(r"\[(?:computeApproxDistances|ComputeDistances)\] Time: ([0-9.]+) s", text)
    computing = sum(float(t) for t in times) if times else None
    total = re.search(r"Processed finished in ([0-9.]+) s", text)
    values = []
    with open(out) as handle:
        for line in handle:
            parts = line.split()
            if len(parts) >= 4 and not line.startswith("//"):
                values.append(float(parts[3]))
    return wall, computing, float(total.group(1)) if total else None, values, command


PYMESHLAB_SCRIPT = r"""
import array, json, sys, time
import pymeshlab
cloud, mesh, out = sys.argv[1:4]
ms = pymeshlab.MeshSet()
started = time.perf_counter()
ms.load_new_mesh(mesh)
ms.load_new_mesh(cloud)
loaded = time.perf_counter()
ms.apply_filter("compute_scalar_by_distance_from_another_mesh_per_vertex", measuremesh=1, refmesh=0, signeddist=True)
per_vertex = time.perf_counter()
values = ms.mesh(1).vertex_scalar_array()
hausdorff = ms.apply_filter("get_hausdorff_distance", sampledmesh=1, targetmesh=0, samplevert=True,
                            sampleedge=False, sampleface=False)
done = time.perf_counter()
array.array("f", [float(v) for v in values]).tofile(open(out, "wb"))
print(json.dumps({"load": loaded - started, "per_vertex": per_vertex - loaded, "hausdorff_time": done - per_vertex,
                  "hausdorff": {k: float(v) for k, v in hausdorff.items()}}))
"""


def pymeshlab(python, folder, cloud, mesh):
    """pymeshlab's signed per-vertex distance from another mesh and its Hausdorff distance (vertex
    samples) of cloud to mesh: (wall seconds, what the script printed, signed values)."""
    out = os.path.join(folder, "pml_out.f32")
    script = os.path.join(folder, "pml.py")
    with open(script, "w") as handle:
        handle.write(PYMESHLAB_SCRIPT)
    started = time.perf_counter()
    printed = subprocess.run([python, script, cloud, mesh, out], check=True, capture_output=True, text=True,
                             timeout=600).stdout.strip().splitlines()
    wall = time.perf_counter() - started
    values = array("f")
    with open(out, "rb") as handle:
        values.frombytes(handle.read())
    return wall, json.loads(printed[-1]), list(values)


def measures(_strata, plates):
    """(thickness of both pairs, change of both pairs): one call for both pairs where the module has
    it (the pairs' trees built side by side), else one call per pair (modules before it)."""
    if hasattr(_strata, "measure_thickness_pairs"):
        return (lambda: _strata.measure_thickness_pairs([{"mesh": plates[i], "inner": plates[i + 1]} for i in range(2)]),
                lambda: _strata.measure_change_pairs([{"mesh": plates[i], "reference": plates[i + 1]} for i in range(2)]))
    return (lambda: [_strata.measure_thickness(plates[i], plates[i + 1]) for i in range(2)],
            lambda: [_strata.measure_change(plates[i], plates[i + 1]) for i in range(2)])


def compare_builds(args):
    """This build against --baseline: --rounds rounds, each one child process per build (this
    one first, then the baseline, alternating which goes first), --repeat calls of each measure
    in each; prints the medians over all rounds of the children's medians."""
    results = {"build": [], "baseline": []}
    for round_ in range(args.rounds):
        order = [("build", args.build), ("baseline", args.baseline)]
        for key, folder in order if round_ % 2 == 0 else reversed(order):
            command = [sys.executable, os.path.abspath(__file__), "--build", folder, "--detail", str(args.detail),
                       "--repeat", str(args.repeat), "--times-only"]
            output = subprocess.run(command, check=True, capture_output=True, text=True).stdout
            results[key].append(json.loads(output.strip().splitlines()[-1]))
    print(f"three plates, detail {args.detail}, both pairs; {args.rounds} rounds x {args.repeat} calls per build, "
          f"interleaved; {os.cpu_count()} cpus, load average {os.getloadavg()[0]:.1f} at the end")
    print("| measure | build | wall median | wall min | CPU median |")
    print("| --- | --- | ---: | ---: | ---: |")
    for measure in ("thickness", "change"):
        for key, folder in (("baseline", args.baseline), ("build", args.build)):
            rows = [r[measure] for r in results[key]]
            how = "one call, pairs side by side" if results[key][0]["pairs_call"] else "one call per pair"
            print(f"| {measure} | {os.path.basename(os.path.normpath(folder))} ({how}) | "
                  f"{statistics.median(r[0] for r in rows) * 1000:,.0f} ms | {min(r[1] for r in rows) * 1000:,.0f} ms | "
                  f"{statistics.median(r[2] for r in rows) * 1000:,.0f} ms |")


def main():
    parser = argparse.ArgumentParser(prog="bench_measure.py")
    parser.add_argument("--build", default="build")
    parser.add_argument("--detail", type=int, default=2)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--cloudcompare", default=shutil.which("CloudCompare") or shutil.which("cloudcompare"))
    parser.add_argument("--pymeshlab-python", default=None)
    parser.add_argument("--baseline", default=None,
                        help="another build folder (e.g. an older commit's): its module is timed in the same run, "
                             "in child processes interleaved with this build's, --rounds times each")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--times-only", action="store_true", help=argparse.SUPPRESS)  # a child of --baseline
    args = parser.parse_args()
    if args.baseline:
        return compare_builds(args)
    _strata = load_strata(args.build)
    plates = [plate(_strata, layer, args.detail) for layer in range(3)]
    triangles = sum(len(p["tri_vertices"]) // 3 for p in plates)
    vertices = ", ".join(f"{len(p['positions']) // 3:,}" for p in plates)
    if not args.times_only:
        print(f"three plates, detail {args.detail}: {triangles:,} triangles, {vertices} vertices; {os.cpu_count()} cpus")
    thickness_all, change_all = measures(_strata, plates)
    t_median, t_min, t_cpu, thickness = timed(thickness_all, args.repeat)
    c_median, c_min, c_cpu, change = timed(change_all, args.repeat)
    if args.times_only:
        print(json.dumps({"thickness": [t_median, t_min, t_cpu], "change": [c_median, c_min, c_cpu],
                          "pairs_call": hasattr(_strata, "measure_thickness_pairs")}))
        return
    print(f"strata measure_thickness, both pairs (closest + normal ray): median {t_median * 1000:.0f} ms, "
          f"min {t_min * 1000:.0f} ms wall; {t_cpu * 1000:.0f} ms CPU")
    print(f"strata measure_change, both pairs (signed closest):          median {c_median * 1000:.0f} ms, "
          f"min {c_min * 1000:.0f} ms wall; {c_cpu * 1000:.0f} ms CPU")
    print(f"  load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cpus")
    for i, result in enumerate(thickness):
        closest = sorted(result["closest"])
        print(f"  pair {i}->{i + 1}: closest median {closest[len(closest) // 2] * 1000:.3f} mm, "
              f"min {closest[0] * 1000:.3f}, max {closest[-1] * 1000:.3f}; normal rays without a hit "
              f"{result['no_hit']}; change == closest: {max(abs(a - b) for a, b in zip(change[i], result['closest'])):.2e}")

    with tempfile.TemporaryDirectory(prefix="strata_bench_measure_") as folder:
        files = []
        for i in range(2):
            cloud, mesh = os.path.join(folder, f"cloud{i}.ply"), os.path.join(folder, f"mesh{i + 1}.ply")
            write_ply(cloud, plates[i]["positions"])
            write_ply(mesh, plates[i + 1]["positions"], plates[i + 1]["tri_vertices"])
            files.append((cloud, mesh))
        if args.cloudcompare:
            wall, computing, total, worst, worst_relative = 0.0, 0.0, 0.0, 0.0, 0.0
            started_cpu = cpu_seconds(resource.RUSAGE_CHILDREN)
            for i, (cloud, mesh) in enumerate(files):
                w, c, t, values, command = cloudcompare(args.cloudcompare, folder, cloud, mesh)
                wall += w
                computing = None if c is None or computing is None else computing + c
                total = None if t is None or total is None else total + t
                d, _ = compare(change[i], values, absolute=False)
                worst, worst_relative = max(worst, d), max(worst_relative, relative(change[i], values))
                tolerance = cloudcompare_tolerance(plates[i], plates[i + 1])
                agree, within, strata_nearer, peer_nearer = agreement(change[i], values, tolerance)
                print(f"  cloudcompare pair {i}: {len(values):,} values; {agree:,} agree with strata's change within "
                      f"{tolerance * 1000:.6f} mm (largest difference {within * 1000:.6f} mm); strata nearer "
                      f"{strata_nearer:,}, cloudcompare nearer {peer_nearer:,}; max |difference| {d * 1000:.3f} mm")
            shown = f"{computing * 1000:.0f} ms distances (its log), " if computing is not None else ""
            shown += f"{total * 1000:.0f} ms load + distances + save (its log), " if total is not None else ""
            children = cpu_seconds(resource.RUSAGE_CHILDREN) - started_cpu
            print(f"cloudcompare -C2M_DIST, both pairs: {shown}{wall * 1000:.0f} ms wall, {children * 1000:.0f} ms CPU "
                  f"incl. start; max |difference| {worst * 1000:.3f} mm, max relative {worst_relative:.2e}")
            print("  command: " + " ".join(os.path.basename(c) if c.startswith(folder) else c for c in command))
            # the same comparison on well-shaped triangles: nested icospheres (not aligned)
            outer, inner = icosphere(_strata, 0.1, 5, 0.0), icosphere(_strata, 0.09, 5, 0.3)
            cloud, mesh = os.path.join(folder, "sphere_cloud.ply"), os.path.join(folder, "sphere_mesh.ply")
            write_ply(cloud, outer["positions"])
            write_ply(mesh, inner["positions"], inner["tri_vertices"])
            ours = _strata.measure_change(outer, inner)
            _, _, _, values, _ = cloudcompare(args.cloudcompare, folder, cloud, mesh)
            tolerance = cloudcompare_tolerance(outer, inner)
            agree, within, strata_nearer, peer_nearer = agreement(ours, values, tolerance)
            d, _ = compare(ours, values, absolute=False)
            print(f"  cloudcompare, nested icospheres r 100 / 90 mm ({len(inner['tri_vertices']) // 3:,} triangles): "
                  f"{agree:,} of {len(values):,} agree within {tolerance * 1000:.6f} mm (largest difference "
                  f"{within * 1000:.6f} mm); strata nearer {strata_nearer:,}, cloudcompare nearer {peer_nearer:,}; "
                  f"max |difference| {d * 1000:.6f} mm")
        else:
            print("cloudcompare: skipped (not installed: apt-get install cloudcompare)")
        if args.pymeshlab_python:
            wall, per_vertex, hausdorff_time, worst, worst_relative = 0.0, 0.0, 0.0, 0.0, 0.0
            started_cpu = cpu_seconds(resource.RUSAGE_CHILDREN)
            for i, (cloud, mesh) in enumerate(files):
                w, printed, values = pymeshlab(args.pymeshlab_python, folder, cloud, mesh)
                wall += w
                per_vertex += printed["per_vertex"]
                hausdorff_time += printed["hausdorff_time"]
                d, n = compare(change[i], values, absolute=False)
                r = relative(change[i], values)
                worst, worst_relative = max(worst, d), max(worst_relative, r)
                ours = [x for x in thickness[i]["closest"] if x == x]
                h = printed["hausdorff"]
                print(f"  pymeshlab pair {i}: {n:,} of {len(values):,} values compared, max |strata change - pymeshlab| "
                      f"{d * 1000:.6f} mm, max relative {r:.2e}; Hausdorff over {int(h['n_samples']):,} vertices: "
                      f"min {h['min'] * 1000:.6f} / mean {h['mean'] * 1000:.6f} / max {h['max'] * 1000:.6f} mm, "
                      f"strata's closest: min {min(ours) * 1000:.6f} / mean {statistics.fmean(ours) * 1000:.6f} / "
                      f"max {max(ours) * 1000:.6f} mm")
            children = cpu_seconds(resource.RUSAGE_CHILDREN) - started_cpu
            print(f"pymeshlab, both pairs: signed per-vertex distance {per_vertex * 1000:.0f} ms, Hausdorff distance "
                  f"{hausdorff_time * 1000:.0f} ms (filters only); {wall * 1000:.0f} ms wall, {children * 1000:.0f} ms "
                  f"CPU incl. start, loading and both filters; max |difference| {worst * 1000:.6f} mm, "
                  f"max relative {worst_relative:.2e}")
        else:
            print("pymeshlab: skipped (pass --pymeshlab-python, a Python with pymeshlab installed)")

if __name__ == "__main__":
    main()

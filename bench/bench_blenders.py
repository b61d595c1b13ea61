"""The zip on each Blender of the matrix: import, render and export times (BENCHMARKS.md, "Packaging").

    python3 bench/bench_blenders.py [--build build] [--repeat 5] [--baseline DIR]

Runs tests/clean_machine/session.py (install the zip as Install from Disk does, import the
add-on with its core, add the sample vessel and make its layers, render the layer view at
512 x 512, export the print) --repeat times in each bpy module that scripts/setup.sh made, each
in a fresh process, and prints the medians. With --baseline DIR (a staged add-on folder of
another build, e.g. one linked against Debian's OpenImageIO) the same session runs in the bpy
4.5 module with that folder and with this build's staged folder build/strata/, interleaved,
and the ratios this / baseline are printed.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
SESSION = os.path.join(ROOT, "tests", "clean_machine", "session.py")
MATRIX = (("bpy 4.2 LTS", ".venv-bpy42"), ("bpy 4.5 LTS", ".venv"), ("bpy 5.0", ".venv-bpy50"),
          ("bpy 5.3 (CPython 3.13)", ".venv-bpy5x"))
PHASES = ("import", "sample_and_layers", "render", "export")


def session(venv, source_flag, source, out, *extra):
    done = subprocess.run([os.path.join(ROOT, venv, "bin", "python"), SESSION, source_flag, source, "--out", out, *extra],
                          capture_output=True, text=True, timeout=600)
    line = next((l for l in done.stdout.splitlines() if l.startswith("SESSION ")), None)
    if line is None or not line.startswith("SESSION {"):
        raise SystemExit(f"bench_blenders: the session in {venv} failed: {line or done.stdout[-2000:]}")
    return json.loads(line[len("SESSION "):])


def medians(runs):
    return {phase: statistics.median(r["times"][phase] for r in runs) for phase in PHASES}


def row(label, values):
    return f"{label:34s} " + " ".join(f"{values[p]:10.3f}" for p in PHASES)


def main():
    parser = argparse.ArgumentParser(prog="bench_blenders.py")
    parser.add_argument("--build", default=os.path.join(ROOT, "build"))
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--baseline", default=None, help="a staged add-on folder to compare with (bpy 4.5)")
    args = parser.parse_args()
    build = os.path.abspath(args.build)
    zips = [f for f in os.listdir(build) if f.startswith("strata-") and f.endswith("-linux_x64.zip")]
    if len(zips) != 1:
        raise SystemExit(f"bench_blenders: one zip expected in {build}, found {zips}")
    zip_path = os.path.join(build, zips[0])
    out = os.path.join(build, "bench_blenders")
    print(f"{'seconds, median of ' + str(args.repeat):34s} " + " ".join(f"{p[:10]:>10s}" for p in PHASES))
    for label, venv in MATRIX:
        if not os.path.exists(os.path.join(ROOT, venv, "bin", "python")):
            print(f"{label:34s} skipped: no {venv}")
            continue
        runs = [session(venv, "--zip", zip_path, out) for _ in range(args.repeat)]
        print(row(f"{label} ({runs[0]['blender']})", medians(runs)), flush=True)
    if args.baseline:
        this, base = [], []
        for _ in range(args.repeat):  # interleaved, so drifts of the shared machine hit both alike
            base.append(session(".venv", "--staged", os.path.abspath(args.baseline), out, "--any-libraries"))
            this.append(session(".venv", "--staged", os.path.join(build, "strata"), out))
        base_m, this_m = medians(base), medians(this)
        print(row("bpy 4.5, baseline (staged)", base_m))
        print(row("bpy 4.5, this build (staged)", this_m))
        print(f"{'ratio this / baseline':34s} " + " ".join(f"{this_m[p] / base_m[p]:10.2f}" for p in PHASES))


if __name__ == "__main__":
    sys.exit(main())

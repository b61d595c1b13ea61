#!/usr/bin/env python3
"""Strata's whole test suite: every runner, one summary line.

1. C++ unit tests (GoogleTest through CTest), built with GCC, then with clang (build-clang/)
2. Blender's own validator (blender_ext.py validate) on the extension zip
3. tests/blender/ in Debian's Blender 3.4 (--background --factory-startup), legacy add-on
4. the Blender matrix: tests/blender/ in the bpy modules 4.2 LTS, 4.5 LTS, 5.0 (CPython 3.11)
   and 5.3 (CPython 3.13, skipped where setup.sh found none), each installing the zip as an
   extension the way Install from Disk does
5. the clean machine: the zip in bpy 5.x and 4.2 inside a private mount namespace (unshare -m)
   where Debian's OpenImageIO, GMP, MPFR, lib3mf, libzip, TBB and Embree cannot load
6. tests/viewport/ in a real Blender 3.4 window under xvfb-run
7. tests/python/ (code and files that need no Blender: docs, figures, the zip's ELF files)
8. the C++ unit tests again, built with ASan + UBSan (scripts/sanitize.sh --blender, build-asan/),
   then tests/blender/ in Blender 3.4 and bpy 4.5 against that module (ASan runtime preloaded)
9. a 30-second smoke of each libFuzzer target over its corpus tests/fuzz/corpus/<target>/
   (scripts/fuzz.sh --smoke, clang build in build-fuzz/); a crash, leak or hang fails it

Each runner's counts are collected; the last line is "N passed, N failed[, N skipped]".
Exits 1 when anything failed or a runner could not report. Run scripts/setup.sh first
(`make test` does).
"""

import json
import os
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BUILD = os.path.join(ROOT, os.environ.get("STRATA_BUILD_DIR", "build"))
RESULTS = os.path.join(ROOT, "out", "test-results")
BLENDER = os.environ.get("STRATA_BLENDER", "blender")
VENV_PYTHON = os.path.join(ROOT, ".venv", "bin", "python")
# the Blender matrix: (label, venv made by scripts/setup.sh); each runs tests/blender/ on the zip
BPY_MATRIX = [
    ("bpy 4.2 LTS module", ".venv-bpy42", "bpy42.json"),
    ("bpy 4.5 LTS module", ".venv", "bpy45.json"),
    ("bpy 5.0 module", ".venv-bpy50", "bpy50.json"),
    ("bpy 5.3 module (CPython 3.13)", ".venv-bpy5x", "bpy5x.json"),
]


def child_environment():
    """This environment without the running interpreter's own folders on PATH: Debian's Blender
    derives its Python's home from the first python3 on PATH, and under pyenv (or a venv) that
    one hides the system's dist-packages (numpy, which the pixel comparisons use)."""
    own = {os.path.dirname(os.path.abspath(sys.executable))}
    pyenv = os.environ.get("PYENV_ROOT")
    keep = [p for p in os.environ.get("PATH", "").split(os.pathsep)
            if p and os.path.abspath(p) not in own and not (pyenv and p.startswith(pyenv))]
    return dict(os.environ, PATH=os.pathsep.join(keep))


def run(name, command, timeout):
    print(f"\n=== {name}: {' '.join(command)}", flush=True)
    started = time.monotonic()
    # Blender (directly, under xvfb-run, or from the figure test) must find the system's Python
    blender = any("blender" in part or part == "xvfb-run" or part.endswith("runner.py") for part in command[:4])
    try:
        code = subprocess.run(command, cwd=ROOT, timeout=timeout,
                              env=child_environment() if blender else None).returncode
    except subprocess.TimeoutExpired:
        print(f"=== {name}: timed out after {timeout} s", flush=True)
        code = -1
    print(f"=== {name}: exit {code} in {time.monotonic() - started:.1f} s", flush=True)
    return code


def from_json(path, code):
    try:
        with open(path, encoding="utf-8") as handle:
            data = json.load(handle)
        counts = (data["passed"], data["failed"], data.get("skipped", 0))
    except (OSError, ValueError, KeyError):
        return (0, 1, 0)  # the runner died before reporting: that is a failure
    if code != 0 and counts[1] == 0:
        return (counts[0], 1, counts[2])  # it reported success but exited badly
    return counts


def from_junit(path):
    """(passed, failed, skipped) of a CTest JUnit file, None when it is missing or broken."""
    try:
        suite = ET.parse(path).getroot()
    except (OSError, ET.ParseError):
        return None
    total = int(suite.get("tests", 0))
    failed = int(suite.get("failures", 0)) + int(suite.get("errors", 0))
    skipped = int(suite.get("skipped", 0) or suite.get("disabled", 0) or 0)
    return (total - failed - skipped, failed, skipped)


def ctest():
    junit = os.path.join(RESULTS, "ctest.xml")
    code = run("C++ unit tests", ["ctest", "--test-dir", BUILD, "-j", "2", "--output-on-failure", "--output-junit", junit,
                                  "--timeout", "600"], 1800)
    counts = from_junit(junit)
    if counts is None:
        return (0, 1, 0)
    passed, failed, skipped = counts
    if code != 0 and failed == 0:
        failed = 1
    return (passed, failed, skipped)


def clang_ctest():
    """The core and its C++ tests built with clang (clang is macOS's compiler family), in build-clang/."""
    import shutil
    if shutil.which("clang++") is None:
        print("\n=== C++ (clang): no clang++ (scripts/setup.sh installs clang)", flush=True)
        return (0, 1, 0)
    folder = os.path.join(ROOT, "build-clang")
    if not os.path.exists(os.path.join(folder, "build.ninja")):
        if run("C++ (clang): configure", ["cmake", "--preset", "linux-x64-clang", "-DSTRATA_BUILD_TESTS=ON"], 600):
            return (0, 1, 0)
    if run("C++ (clang): build", ["cmake", "--build", folder, "--target", "strata_tests"], 3600):
        return (0, 1, 0)
    junit = os.path.join(RESULTS, "ctest-clang.xml")
    code = run("C++ (clang)", ["ctest", "--test-dir", folder, "-j", "2", "--output-on-failure", "--output-junit",
                               junit, "--timeout", "600"], 1800)
    counts = from_junit(junit)
    if counts is None:
        return (0, 1, 0)
    passed, failed, skipped = counts
    return (passed, failed or (1 if code else 0), skipped)


def blender_tests(name, command_prefix, results_name, timeout=1800):
    path = os.path.join(RESULTS, results_name)
    if os.path.exists(path):
        os.remove(path)
    code = run(name, command_prefix + ["--build", BUILD, "--results", path], timeout)
    return from_json(path, code)


def bpy_module_tests(name, venv, results_name):
    python = os.path.join(ROOT, venv, "bin", "python")
    if not os.path.exists(python):
        if venv == ".venv-bpy5x":
            print(f"\n=== {name}: skipped: no CPython 3.13", flush=True)
        else:
            print(f"\n=== {name}: no {venv} (run scripts/setup.sh)", flush=True)
            return (0, 1, 0)
        return (0, 0, 1)
    return blender_tests(name, [python, "tests/blender/runner.py", "--zip"], results_name)


def clean_machine_tests():
    """The zip in bpy 5.x and 4.2 inside a private mount namespace that hides Debian's OpenImageIO,
    GMP, MPFR, lib3mf, libzip, TBB, Embree and what they load (tests/clean_machine/run.py)."""
    path = os.path.join(RESULTS, "clean_machine.json")
    if os.path.exists(path):
        os.remove(path)
    code = run("clean machine", [sys.executable, "tests/clean_machine/run.py", "--build", BUILD, "--results", path],
               1500)
    return from_json(path, code)


def extension_validation():
    """Blender's own validator on the zip (the build ran it too; a zip edited since fails here)."""
    import glob
    tools = sorted(glob.glob(os.path.join(ROOT, ".venv", "lib", "python3*", "site-packages", "bpy", "*", "scripts",
                                          "addons_core", "bl_pkg", "cli", "blender_ext.py")))
    zips = glob.glob(os.path.join(BUILD, "strata-*-linux_x64.zip"))
    if not tools or len(zips) != 1:
        print(f"\n=== extension validation: needs one zip and blender_ext.py, found {zips} and {tools}", flush=True)
        return (0, 1, 0)
    code = run("extension validation", [VENV_PYTHON, tools[-1], "validate", zips[0]], 300)
    return (1, 0, 0) if code == 0 else (0, 1, 0)


def plain_python_tests():
    folder = os.path.join(ROOT, "tests", "python")
    if not os.path.isdir(folder):
        return (0, 0, 0)
    path = os.path.join(RESULTS, "python.json")
    if os.path.exists(path):
        os.remove(path)
    # the project venv's Python: its matplotlib makes the benchmark plots the figure test regenerates
    code = run("plain Python tests", [VENV_PYTHON, os.path.join(folder, "runner.py"), "--build", BUILD,
                                      "--results", path], 3600)  # make figures twice over, the click-through included
    return from_json(path, code)


# --- sanitizers: the core, the binding and the C++ tests built with ASan + UBSan (build-asan/,
# scripts/sanitize.sh, docs/hardening.md); STRATA_SKIP_SANITIZE=1 leaves this suite out
def sanitized_ctest():
    if os.environ.get("STRATA_SKIP_SANITIZE") == "1":
        print("\n=== C++ under ASan + UBSan: skipped (STRATA_SKIP_SANITIZE=1)", flush=True)
        return (0, 0, 1)
    junit = os.path.join(RESULTS, "ctest-asan.xml")
    build_asan = os.path.join(ROOT, os.environ.get("STRATA_ASAN_BUILD_DIR", "build-asan"))
    for stale in (junit, os.path.join(build_asan, "blender-asan.json"), os.path.join(build_asan, "bpy45-asan.json")):
        if os.path.exists(stale):
            os.remove(stale)
    # its Blender runs need the same PATH as the other Blender suites (see child_environment)
    env_junit = dict(child_environment(), STRATA_ASAN_JUNIT=junit)
    print("\n=== C++ under ASan + UBSan: scripts/sanitize.sh --blender", flush=True)
    started = time.monotonic()
    try:
        code = subprocess.run(["scripts/sanitize.sh", "--blender"], cwd=ROOT, env=env_junit, timeout=3000).returncode
    except subprocess.TimeoutExpired:
        code = -1
    print(f"=== C++ under ASan + UBSan: exit {code} in {time.monotonic() - started:.1f} s", flush=True)
    counts = from_junit(junit)
    if counts is None:
        return (0, 1, 0)
    passed, failed, skipped = counts
    for name in ("blender-asan.json", "bpy45-asan.json"):  # tests/blender/ against the sanitized module
        path = os.path.join(ROOT, os.environ.get("STRATA_ASAN_BUILD_DIR", "build-asan"), name)
        if os.path.exists(path):
            counts = from_json(path, 0)
            passed, failed, skipped = passed + counts[0], failed + counts[1], skipped + counts[2]
    if code != 0 and failed == 0:
        failed = 1
    return (passed, failed, skipped)
# --- end of sanitizers


def fuzz_smoke():
    """Each fuzz target for 30 s over its committed corpus (docs/hardening.md, "Fuzzing"): one
    test per target, failed by any finding or by a target that did not run to its end."""
    path = os.path.join(RESULTS, "fuzz-smoke.json")
    if os.path.exists(path):
        os.remove(path)
    print("\n=== fuzz smoke: scripts/fuzz.sh --smoke 30", flush=True)
    started = time.monotonic()
    try:
        code = subprocess.run(["scripts/fuzz.sh", "--smoke", "30"], cwd=ROOT, timeout=7200,
                              env=dict(os.environ, STRATA_FUZZ_RESULTS=path)).returncode
    except subprocess.TimeoutExpired:
        code = -1
    print(f"=== fuzz smoke: exit {code} in {time.monotonic() - started:.1f} s", flush=True)
    return from_json(path, code)


def main():
    os.makedirs(RESULTS, exist_ok=True)
    blender_script = ["--python-exit-code", "1", "--python", "tests/blender/runner.py", "--"]
    viewport_script = ["--python-exit-code", "1", "--python", "tests/viewport/runner.py", "--"]
    suites = [
        ("C++ (CTest)", ctest),
        ("C++ (clang)", clang_ctest),
        ("extension validation", extension_validation),
        ("Blender 3.4 background", lambda: blender_tests(
            "Blender 3.4 background", [BLENDER, "--background", "--factory-startup"] + blender_script,
            "blender34.json")),
    ] + [(name, lambda name=name, venv=venv, results=results: bpy_module_tests(name, venv, results))
          for name, venv, results in BPY_MATRIX] + [
        ("clean machine (unshare -m)", clean_machine_tests),
        ("Blender 3.4 window (xvfb)", lambda: blender_tests(
            "Blender 3.4 window (xvfb)", ["xvfb-run", "-a", "-s", "-screen 0 1280x1024x24", BLENDER,
                                          "--factory-startup"] + viewport_script, "viewport.json",
            timeout=3600)),  # the first session's click-through alone takes up to 15 minutes on 2 cores
        ("plain Python", plain_python_tests),
        ("C++ under ASan + UBSan", sanitized_ctest),
        ("fuzz smoke (30 s a target)", fuzz_smoke),
    ]
    totals = [0, 0, 0]
    rows = []
    for name, suite in suites:
        counts = suite()
        rows.append((name, counts))
        totals = [t + c for t, c in zip(totals, counts)]
    print("\n=== summary")
    for name, (passed, failed, skipped) in rows:
        print(f"  {name:28s} {passed:5d} passed, {failed:3d} failed, {skipped:3d} skipped")
    print(f"{totals[0]} passed, {totals[1]} failed, {totals[2]} skipped", flush=True)
    return 1 if totals[1] else 0


if __name__ == "__main__":
    sys.exit(main())

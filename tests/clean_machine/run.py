"""The zip on a "clean machine": this one, with Debian's OpenImageIO, GMP, MPFR, lib3mf,
libzip, TBB and Embree hidden, and every library those load that Blender itself does not.

    python3 tests/clean_machine/run.py [--build DIR] [--results FILE]

A private mount namespace (``unshare -m``; ``unshare -rm`` when not root) binds /dev/null over
each of those files, so inside it they exist but cannot load, and nothing outside changes (the
host check below). There tests/clean_machine/session.py installs the zip in the bpy 5.x module
(.venv-bpy5x, CPython 3.13) and in the bpy 4.2 module (.venv-bpy42), makes the sample's layers,
renders the layer view and exports the print. Each session is one test; a third checks that
the host still reads the hidden libraries. Prints "clean machine: N passed, N failed, N skipped"
and writes those counts as JSON to --results.
"""

import argparse
import glob
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SESSION = os.path.join(ROOT, "tests", "clean_machine", "session.py")
LIBRARY_DIRS = ("/usr/lib/x86_64-linux-gnu", "/lib/x86_64-linux-gnu")
# Debian's builds of what Strata used to link, and of the libraries Blender bundles its own of
HIDDEN_ROOTS = ("libOpenImageIO.so*", "libOpenImageIO_Util.so*", "libgmp.so*", "libgmpxx.so*", "libmpfr.so*",
                "lib3mf.so*", "libzip.so*", "libtbb.so*", "libtbbmalloc.so*", "libembree*.so*")
KEEP = ("libc.so", "libm.so", "libpthread.so", "libdl.so", "librt.so", "libgcc_s.so", "libstdc++.so", "libz.so",
        "ld-linux")
SESSIONS = (("bpy 5.x (CPython 3.13)", ".venv-bpy5x"), ("bpy 4.2 LTS", ".venv-bpy42"))


def ldd(path):
    """The files ``path`` loads (resolved), by ldd."""
    done = subprocess.run(["ldd", path], capture_output=True, text=True)
    return {os.path.realpath(m) for m in re.findall(r"=>\s+(/\S+)", done.stdout)}


def hidden_files(venvs):
    roots = set()
    for folder in LIBRARY_DIRS:
        for pattern in HIDDEN_ROOTS:
            roots.update(os.path.realpath(p) for p in glob.glob(os.path.join(folder, pattern)))
    roots = {p for p in roots if os.path.isfile(p)}
    closure = set(roots)
    for root in roots:
        closure |= ldd(root)
    blender = set()  # what Blender (the bpy module and its interpreter) loads itself
    for venv in venvs:
        python = os.path.realpath(os.path.join(venv, "bin", "python"))
        blender |= ldd(python)
        modules = glob.glob(os.path.join(os.path.dirname(os.path.dirname(python)), "lib", "python3*", "lib-dynload",
                                         "*.so"))  # its interpreter's own extension modules (ctypes, ssl, ...)
        bpy = os.path.join(venv, "lib", "python3*", "site-packages", "bpy")
        modules += glob.glob(os.path.join(bpy, "*.so")) + glob.glob(os.path.join(bpy, "lib", "*.so*"))
        for module in modules:
            if os.path.isfile(module):
                blender |= ldd(module)
    for tool in ("mount", "sh", "unshare"):  # what the namespace itself runs before the sessions
        if shutil.which(tool):
            blender |= ldd(shutil.which(tool))
    hidden = {p for p in closure - blender if not os.path.basename(p).startswith(KEEP)}
    return sorted(hidden), sorted({os.path.basename(p) for p in roots})


def namespace_command():
    if shutil.which("unshare") is None:
        return None
    prefix = ["unshare", "-m"] if os.geteuid() == 0 else ["unshare", "-rm"]
    if subprocess.run(prefix + ["true"], capture_output=True).returncode != 0:
        return None
    return prefix


def main():
    parser = argparse.ArgumentParser(prog="run.py")
    parser.add_argument("--build", default=os.path.join(ROOT, "build"))
    parser.add_argument("--results", default=None)
    args = parser.parse_args()
    counts = {"passed": 0, "failed": 0, "skipped": 0}

    def report():
        print(f"clean machine: {counts['passed']} passed, {counts['failed']} failed, {counts['skipped']} skipped",
              flush=True)
        if args.results:
            with open(args.results, "w", encoding="utf-8") as handle:
                json.dump(counts, handle)
        return 1 if counts["failed"] else 0

    zips = glob.glob(os.path.join(os.path.abspath(args.build), "strata-*-linux_x64.zip"))
    prefix = namespace_command()
    if len(zips) != 1 or prefix is None:
        print(f"clean machine: needs one zip (found {zips}) and unshare -m (found {prefix})", flush=True)
        counts["failed"] += 1
        return report()
    venvs = [(label, os.path.join(ROOT, venv)) for label, venv in SESSIONS]
    present = [(label, venv) for label, venv in venvs if os.path.exists(os.path.join(venv, "bin", "python"))]
    for label, venv in venvs:
        if (label, venv) not in present:
            reason = "no CPython 3.13" if venv.endswith("bpy5x") else f"no {os.path.basename(venv)}"
            print(f"clean machine: {label}: skipped: {reason} (run scripts/setup.sh)", flush=True)
            counts["skipped" if venv.endswith("bpy5x") else "failed"] += 1
    hidden, root_names = hidden_files([venv for _label, venv in present])
    print(f"clean machine: hiding {len(hidden)} libraries: {' '.join(os.path.basename(p) for p in hidden)}",
          flush=True)
    work = tempfile.mkdtemp(prefix="strata_clean_")
    script = os.path.join(work, "inside.sh")
    with open(script, "w", encoding="utf-8") as handle:
        handle.write("set -u\nmount --make-rprivate / || exit 90\n")
        for path in hidden:
            handle.write(f"mount --bind /dev/null '{path}' || exit 91\n")
        for index, (label, venv) in enumerate(present):
            out = os.path.join(work, f"session{index}")
            hide = " ".join(f"'{name}'" for name in root_names)
            handle.write(f"echo '=== {label}'\n'{venv}/bin/python' '{SESSION}' --zip '{zips[0]}' --out '{out}' "
                         f"--hidden {hide} 2>&1\n")
    done = subprocess.run(prefix + ["sh", script], capture_output=True, text=True, timeout=1200)
    print(done.stdout[-6000:], done.stderr[-2000:], sep="\n", flush=True)
    if done.returncode in (90, 91):
        print(f"clean machine: the namespace could not hide the libraries (exit {done.returncode})", flush=True)
        counts["failed"] += 1
        return report()
    for label, _venv in present:
        section = done.stdout.split(f"=== {label}\n", 1)[-1].split("\n=== ", 1)[0]
        result = next((line for line in section.splitlines() if line.startswith("SESSION ")), "")
        if result.startswith("SESSION {"):
            times = json.loads(result[len("SESSION "):])["times"]
            print(f"clean machine: {label}: passed (import {times['import']:.2f} s, render {times['render']:.2f} s, "
                  f"export {times['export']:.2f} s)", flush=True)
            counts["passed"] += 1
        else:
            print(f"clean machine: {label}: FAILED: {result or 'no session result'}", flush=True)
            counts["failed"] += 1
    # the host is unaffected: the hidden files still read as libraries out here
    intact = all(open(p, "rb").read(4) == b"\x7fELF" for p in hidden)
    print(f"clean machine: the host still reads the {len(hidden)} hidden libraries: {intact}", flush=True)
    counts["passed" if intact and hidden else "failed"] += 1
    shutil.rmtree(work, ignore_errors=True)
    return report()


if __name__ == "__main__":
    sys.exit(main())

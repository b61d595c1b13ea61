"""The extension zip is self-contained: every ELF file in it needs only the manylinux allow-list
plus libraries that ship beside it (found through an $ORIGIN-relative RUNPATH), no symbol newer
than the glibc floor written in the README, and the module exports nothing but its init
function, so none of its libraries' symbols can clash with those Blender bundles."""

import glob
import os
import re
import shutil
import subprocess
import tempfile
import unittest
import zipfile

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
# the manylinux policy's libraries that every Linux has (libz included)
ALLOWED = {"libc.so.6", "libm.so.6", "libpthread.so.0", "libdl.so.2", "librt.so.1", "libgcc_s.so.1",
           "libstdc++.so.6", "libz.so.1", "ld-linux-x86-64.so.2"}
GLIBC_FLOOR = (2, 28)  # Blender's own; the README states it
GLIBCXX_FLOOR = (3, 4, 29)  # GCC 11's libstdc++ (RHEL/Rocky 9, Ubuntu 22.04, Debian 12); the README states it


def version_tuple(text):
    return tuple(int(part) for part in text.split("."))


def build_dir():
    return os.environ.get("STRATA_BUILD_DIR", os.path.join(ROOT, "build"))


class SelfContainedZipTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        for tool in ("objdump", "readelf"):
            if shutil.which(tool) is None:
                raise unittest.SkipTest(f"needs {tool} (binutils)")
        zips = glob.glob(os.path.join(build_dir(), "strata-*-linux_x64.zip"))
        if len(zips) != 1:
            raise AssertionError(f"one extension zip expected in {build_dir()}, found {zips} (build first)")
        cls.folder = tempfile.mkdtemp(prefix="strata_zip_elf_")
        with zipfile.ZipFile(zips[0]) as archive:
            archive.extractall(cls.folder)
        cls.elves = {}
        for path in glob.glob(os.path.join(cls.folder, "**", "*"), recursive=True):
            if os.path.isfile(path):
                with open(path, "rb") as handle:
                    if handle.read(4) == b"\x7fELF":
                        cls.elves[os.path.relpath(path, cls.folder)] = path
        cls.shipped = {os.path.basename(p) for p in cls.elves.values()}

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.folder, ignore_errors=True)

    def dynamic(self, path):
        return subprocess.run(["readelf", "-d", "-W", path], check=True, capture_output=True, text=True).stdout

    def symbols(self, path):
        return subprocess.run(["objdump", "-T", "-w", path], check=True, capture_output=True, text=True).stdout

    def test_the_zip_holds_the_module_and_the_libraries_it_loads(self):
        self.assertIn("_strata.abi3.so", self.elves)
        self.assertIn("libOpenImageIO.so.3.2.2", self.shipped)
        self.assertIn("libgmp.so.10", self.shipped)

    def test_every_elf_needs_only_the_allow_list_and_what_ships_in_the_zip(self):
        for name, path in self.elves.items():
            needed = set(re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", self.dynamic(path)))
            foreign = needed - ALLOWED - self.shipped
            self.assertFalse(foreign, f"{name} needs libraries a clean machine lacks: {sorted(foreign)}")

    def test_the_module_finds_its_libraries_beside_itself_never_on_the_build_machine(self):
        for name, path in self.elves.items():
            paths = re.findall(r"\((?:RUNPATH|RPATH)\)\s+Library r(?:un)?path: \[([^\]]*)\]", self.dynamic(path))
            for entry in ":".join(paths).split(":"):
                if entry:
                    self.assertTrue(entry.startswith("$ORIGIN"), f"{name} searches {entry}")
        module = self.dynamic(self.elves["_strata.abi3.so"])
        self.assertIn("Library runpath: [$ORIGIN/lib]", module)

    def test_no_elf_needs_glibc_or_libstdcxx_newer_than_the_floor(self):
        for name, path in self.elves.items():
            text = self.symbols(path)
            glibc = [version_tuple(v) for v in re.findall(r"\bGLIBC_([0-9.]+)\b", text)]
            glibcxx = [version_tuple(v) for v in re.findall(r"\bGLIBCXX_([0-9.]+)\b", text)]
            if glibc:
                self.assertLessEqual(max(glibc), GLIBC_FLOOR, f"{name}: {self.newest(text, 'GLIBC', GLIBC_FLOOR)}")
            if glibcxx:
                self.assertLessEqual(max(glibcxx), GLIBCXX_FLOOR,
                                     f"{name}: {self.newest(text, 'GLIBCXX', GLIBCXX_FLOOR)}")

    @staticmethod
    def newest(text, prefix, floor):
        """The symbols above the floor, for the failure message."""
        above = []
        for line in text.splitlines():
            found = re.search(rf"\b{prefix}_([0-9.]+)\b", line)
            if found and version_tuple(found.group(1)) > floor:
                above.append(line.split()[-1] + "@" + found.group(0))
        return sorted(set(above))

    def test_the_module_exports_only_its_init_function(self):
        exported = set()
        for line in self.symbols(self.elves["_strata.abi3.so"]).splitlines():
            found = re.match(r"^[0-9a-f]{16} ([gw!lu ])\S*.*?\s(\S+)\s+[0-9a-f]{16}\s+.*?(\S+)$", line)
            if found and found.group(1) in "gwu" and found.group(2) != "*UND*":
                exported.add(found.group(3))
        self.assertEqual(sorted(exported), ["PyInit__strata"])

if __name__ == "__main__":
    unittest.main()

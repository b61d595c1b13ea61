"""Every figure and screenshot that README and docs show exists, is not blank, and is what
`make figures` makes today: the command is run into a temporary folder and each committed
file must have the same size as its regenerated twin."""

import glob
import os
import re
import subprocess
import tempfile
import unittest

import pngcheck

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
FIGURES = os.path.join(ROOT, "docs", "figures")
IMAGE_LINK = re.compile(r"!\[[^\]]*\]\(([^)\s]+\.png)\)")


def documents():
    return [os.path.join(ROOT, "README.md")] + sorted(glob.glob(os.path.join(ROOT, "docs", "*.md")))


def referenced_images():
    found = {}
    for doc in documents():
        with open(doc, encoding="utf-8") as handle:
            for link in IMAGE_LINK.findall(handle.read()):
                found.setdefault(os.path.normpath(os.path.join(os.path.dirname(doc), link)), doc)
    return found


class FiguresTest(unittest.TestCase):
    def test_every_image_the_docs_show_exists_and_is_not_blank(self):
        images = referenced_images()
        self.assertGreater(len(images), 10, "README and docs show the figures")
        for path, doc in images.items():
            self.assertTrue(os.path.isfile(path), f"{os.path.relpath(doc, ROOT)} shows missing {path}")
            self.assertTrue(pngcheck.looks_drawn(path), f"{path} looks blank")

    def test_make_figures_regenerates_every_committed_figure_at_the_same_size(self):
        out = tempfile.mkdtemp(prefix="strata_figures_")
        build = os.environ.get("STRATA_BUILD_DIR", os.path.join(ROOT, "build"))
        blender = subprocess.run(
            ["xvfb-run", "-a", "-s", "-screen 0 1280x1024x24", "blender", "--factory-startup", "--python-exit-code",
             "1", "--python", os.path.join(ROOT, "scripts", "figures.py"), "--", "--build", build, "--out", out],
            cwd=ROOT, capture_output=True, text=True, timeout=1200)
        self.assertEqual(blender.returncode, 0, blender.stdout[-3000:] + blender.stderr[-3000:])
        session = subprocess.run(
            ["xvfb-run", "-a", "-s", "-screen 0 1280x1024x24", "blender", "--factory-startup", "--python",
             os.path.join(ROOT, "scripts", "first_session.py"), "--", "--build", build, "--out", out],
            cwd=ROOT, capture_output=True, text=True, timeout=1200)
        self.assertEqual(session.returncode, 0, session.stdout[-3000:] + session.stderr[-3000:])
        plots = subprocess.run([os.path.join(ROOT, ".venv", "bin", "python"),
                                os.path.join(ROOT, "scripts", "plot_benchmarks.py"), "--benchmarks",
                                os.path.join(ROOT, "BENCHMARKS.md"), "--out", out],
                               cwd=ROOT, capture_output=True, text=True, timeout=300)
        self.assertEqual(plots.returncode, 0, plots.stdout + plots.stderr)
        committed = sorted(glob.glob(os.path.join(FIGURES, "*.png")))
        self.assertTrue(committed, "docs/figures holds the committed figures")
        for path in committed:
            twin = os.path.join(out, os.path.basename(path))
            self.assertTrue(os.path.isfile(twin), f"make figures no longer makes {os.path.basename(path)}")
            self.assertEqual(pngcheck.read_png(path)[:2], pngcheck.read_png(twin)[:2],
                             f"{os.path.basename(path)}: committed size differs from today's output (stale)")
            self.assertTrue(pngcheck.looks_drawn(twin), f"today's {os.path.basename(path)} looks blank")

#!/usr/bin/env python3
"""Seed corpora for the libFuzzer targets, made from the test fixtures.

    python3 tests/fuzz/make_corpus.py OUT_DIR

The committed corpora, tests/fuzz/corpus/<target>/, started from these seeds and hold what the
campaigns found since that reaches new coverage (scripts/fuzz.sh --merge, docs/hardening.md).
Run this again only for a new target or new fixtures: write into build-fuzz/corpus/ and merge.

Writes OUT_DIR/<target>/seed-*: the fixture textures of tests/data converted by oiiotool (when
installed) to every format fuzz_image_read opens, tiny valid PTM / HSH / relight files for
fuzz_rti_read, MetaImage / TIFF / raw volumes for fuzz_volume_read. The first byte of each seed
is the target's selector (which extension or reader the rest is handed to). Targets fed by
FuzzedDataProvider (meshes, windows, textures, renders) start from a few structured byte
patterns: their inputs are not files.
"""

import glob
import os
import shutil
import struct
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FIXTURES = os.path.join(ROOT, "tests", "data")
IMAGE_EXTENSIONS = [".png", ".jpg", ".exr", ".tif", ".tga", ".bmp", ".hdr", ".jpeg"]  # fuzz_image_read order


def write(folder, name, data):
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, name), "wb") as handle:
        handle.write(data)


def image_seeds(out):
    folder = os.path.join(out, "fuzz_image_read")
    pngs = sorted(glob.glob(os.path.join(FIXTURES, "**", "*.png"), recursive=True))
    for i, png in enumerate(pngs):
        with open(png, "rb") as handle:
            write(folder, f"seed-{i}-png", bytes([0]) + handle.read())
    oiiotool = shutil.which("oiiotool")
    if not oiiotool or not pngs:
        return
    with tempfile.TemporaryDirectory() as tmp:
        for i, png in enumerate(pngs[:3]):
            for selector, ext in enumerate(IMAGE_EXTENSIONS):
                target = os.path.join(tmp, f"small{i}{ext}")
                # 8x8 keeps the seeds (and so every mutation) fast; a grey and an RGBA variant
                args = [oiiotool, png, "--resize", "8x8", "-o", target]
                if subprocess.run(args, capture_output=True).returncode != 0:
                    continue
                with open(target, "rb") as handle:
                    write(folder, f"seed-{i}-{ext[1:]}", bytes([selector]) + handle.read())


def rti_seeds(out):
    folder = os.path.join(out, "fuzz_rti_read")
    w = h = 2
    ptm = b"PTM_1.2\nPTM_FORMAT_LRGB\n2\n2\n1.0 1.0 1.0 1.0 1.0 1.0\n0 0 0 0 0 0\n" + bytes(range(w * h * 9))
    write(folder, "seed-ptm-lrgb", bytes([0]) + ptm)
    ptm_rgb = b"PTM_1.2\nPTM_FORMAT_RGB\n2\n2\n1 1 1 1 1 1\n0 0 0 0 0 0\n" + bytes(range(w * h * 18))
    write(folder, "seed-ptm-rgb", bytes([0]) + ptm_rgb)
    ptm_lum = b"PTM_1.2\nPTM_FORMAT_LUM\n2\n2\n1 1 1 1 1 1\n0 0 0 0 0 0\n" + bytes(range(w * h * 6))
    write(folder, "seed-ptm-lum", bytes([0]) + ptm_lum)
    terms = 4
    hsh = b"#HSH1.2\n3\n2 2 3\n4 2 1\n" + struct.pack("<8f", *([1.0] * 4 + [0.0] * 4)) + bytes(range(w * h * 3 * terms))
    write(folder, "seed-hsh", bytes([1]) + hsh)
    info = b'{"width": 2, "height": 2, "basis": "ptm", "colorspace": "lrgb", "nplanes": 9, "type": "ptm",' \
           b' "scale": [1,1,1,1,1,1,1,1,1], "bias": [0,0,0,0,0,0,0,0,0]}'
    write(folder, "seed-relight", bytes([2]) + info)


def volume_seeds(out):
    folder = os.path.join(out, "fuzz_volume_read")
    header = (b"ObjectType = Image\nNDims = 3\nDimSize = 3 3 3\nElementSpacing = 1 1 2\n"
              b"ElementType = MET_UCHAR\nElementDataFile = LOCAL\n")
    write(folder, "seed-mhd-u8", bytes([0]) + header + bytes(i * 9 for i in range(27)))
    header16 = header.replace(b"MET_UCHAR", b"MET_SHORT").replace(b"LOCAL", b"LOCAL\nBinaryDataByteOrderMSB = True")
    write(folder, "seed-mhd-i16", bytes([0]) + header16 + bytes(54))
    oiiotool = shutil.which("oiiotool")
    pngs = sorted(glob.glob(os.path.join(FIXTURES, "**", "*height*.png"), recursive=True))
    if oiiotool and pngs:
        with tempfile.TemporaryDirectory() as tmp:
            target = os.path.join(tmp, "slice.tif")
            args = [oiiotool, pngs[0], "--resize", "4x4", "--ch", "0", "-d", "uint16", "-o", target]
            if subprocess.run(args, capture_output=True).returncode == 0:
                with open(target, "rb") as handle:
                    write(folder, "seed-tif", bytes([1]) + handle.read())
    write(folder, "seed-raw", bytes([2]) + bytes(range(64)))


def struct_seeds(out):
    # FuzzedDataProvider targets: a zero pattern, a ramp and an all-ones pattern are enough to
    # start; coverage guidance does the rest
    for target in ("fuzz_mesh_check", "fuzz_prepare_mesh", "fuzz_clip", "fuzz_texture_rewrite", "fuzz_render",
                   "fuzz_validate", "fuzz_print_export", "fuzz_height_to_normal", "fuzz_rti_bake"):
        folder = os.path.join(out, target)
        write(folder, "seed-zero", bytes(256))
        write(folder, "seed-ramp", bytes(i & 255 for i in range(1024)))
        write(folder, "seed-ones", b"\xff" * 256)


def main():
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    out = sys.argv[1]
    image_seeds(out)
    rti_seeds(out)
    volume_seeds(out)
    struct_seeds(out)
    for target in sorted(os.listdir(out)):
        print(f"make_corpus: {target}: {len(os.listdir(os.path.join(out, target)))} seeds")


if __name__ == "__main__":
    main()

"""Writes the example layered artifact of docs/manifest.md (run with any Python 3; no packages).

    python3 tests/data/manifest_example/generate.py

Three nested layers of a small vessel-like sphere, one file format each, with textures, a
micro-profilometry-like height map converted to a normal map, and epochs:
  Paint    paint.obj (UVs) + base colour / normal / roughness / metallic / occlusion PNGs;
           epochs: 0 as is, 100 eroded (same topology: shape key), 200 faded colours (texture)
  Coating  coating.ply + a height map turned into a normal map; epoch 150 is a cracked,
           coarser mesh (different topology: a variant mesh)
  Core     core.stl, tinted
The files are small text meshes and 8 x 8 PNGs so they can live in the repository.
"""

import math
import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))


def png(path, width, height, pixel, channels=3):
    """An 8-bit PNG; pixel(x, y) gives `channels` values 0..255 with y = 0 the top row."""
    color_type = {1: 0, 3: 2, 4: 6}[channels]
    raw = b"".join(b"\0" + bytes(v for x in range(width) for v in pixel(x, y)) for y in range(height))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    with open(path, "wb") as handle:
        handle.write(b"\x89PNG\r\n\x1a\n")
        handle.write(chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, color_type, 0, 0, 0)))
        handle.write(chunk(b"IDAT", zlib.compress(raw, 9)))
        handle.write(chunk(b"IEND", b""))


def sphere(radius, segments, rings, wobble=0.0):
    """(vertices, uvs per vertex-ring grid, triangles as (v, uv) index triples): a UV sphere."""
    verts, uvs, tris = [], [], []
    verts.append((0.0, 0.0, radius))
    for i in range(1, rings):
        theta = math.pi * i / rings
        for j in range(segments):
            phi = 2 * math.pi * j / segments
            r = radius * (1.0 + wobble * math.sin(3 * phi) * math.sin(2 * theta))
            verts.append((r * math.sin(theta) * math.cos(phi), r * math.sin(theta) * math.sin(phi), r * math.cos(theta)))
    verts.append((0.0, 0.0, -radius))
    south = len(verts) - 1
    for i in range(rings + 1):
        for j in range(segments + 1):
            uvs.append((j / segments, 1.0 - i / rings))

    def v(i, j):
        if i == 0:
            return 0
        if i == rings:
            return south
        return 1 + (i - 1) * segments + (j % segments)

    def t(i, j):
        return i * (segments + 1) + j

    for i in range(rings):
        for j in range(segments):
            a, b, c, d = (i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)
            if i != 0:
                tris.append(tuple((v(*p), t(*p)) for p in (a, b, d)))
            if i != rings - 1:
                tris.append(tuple((v(*p), t(*p)) for p in (b, c, d)))
    return verts, uvs, tris


def write_obj(path, verts, uvs, tris, name):
    with open(path, "w", encoding="ascii") as out:
        out.write(f"# Strata example layer\no {name}\n")
        for x, y, z in verts:
            out.write(f"v {x:.6f} {y:.6f} {z:.6f}\n")
        for u, w in uvs:
            out.write(f"vt {u:.6f} {w:.6f}\n")
        for tri in tris:
            out.write("f " + " ".join(f"{vi + 1}/{ti + 1}" for vi, ti in tri) + "\n")


def write_ply(path, verts, tris):
    with open(path, "w", encoding="ascii") as out:
        out.write("ply\nformat ascii 1.0\ncomment Strata example layer\n")
        out.write(f"element vertex {len(verts)}\nproperty float x\nproperty float y\nproperty float z\n")
        out.write(f"element face {len(tris)}\nproperty list uchar int vertex_indices\nend_header\n")
        for x, y, z in verts:
            out.write(f"{x:.6f} {y:.6f} {z:.6f}\n")
        for tri in tris:
            out.write("3 " + " ".join(str(vi) for vi, _ in tri) + "\n")


def write_stl(path, verts, tris, name):
    with open(path, "w", encoding="ascii") as out:
        out.write(f"solid {name}\n")
        for tri in tris:
            p = [verts[vi] for vi, _ in tri]
            e1 = [p[1][k] - p[0][k] for k in range(3)]
            e2 = [p[2][k] - p[0][k] for k in range(3)]
            n = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]]
            length = math.sqrt(sum(c * c for c in n)) or 1.0
            out.write(f"facet normal {n[0] / length:.6f} {n[1] / length:.6f} {n[2] / length:.6f}\n outer loop\n")
            for x, y, z in p:
                out.write(f"  vertex {x:.6f} {y:.6f} {z:.6f}\n")
            out.write(" endloop\nendfacet\n")
        out.write(f"endsolid {name}\n")


MANIFEST = """{
  "strata_manifest": 1,
  "name": "Example Vessel",
  "unit": "cm",
  "up_axis": "Z",
  "epoch_label": "year",
  "layers": [
    {
      "name": "Paint",
      "mesh": "paint.obj",
      "textures": {
        "base_color": "textures/paint_color.png",
        "normal": "textures/paint_normal.png",
        "roughness": {"path": "textures/paint_roughness.png", "color_space": "Non-Color"},
        "metallic": "textures/paint_metallic.png",
        "occlusion": "textures/paint_occlusion.png"
      },
      "normal_strength": 0.8,
      "tint": [0.9, 0.62, 0.28],
      "highlight": true,
      "epochs": [
        {"time": 0},
        {"time": 100, "mesh": "paint_eroded.obj"},
        {"time": 200, "mesh": "paint_eroded.obj", "textures": {"base_color": "textures/paint_color_faded.png"}}
      ]
    },
    {
      "name": "Coating",
      "mesh": "coating.ply",
      "textures": {"height": "textures/coating_height.png"},
      "height_to_normal": {"size": [4.0, 2.0], "height_scale": 0.5, "strength": 1.0},
      "tint": [0.25, 0.55, 0.85],
      "tint_strength": 0.5,
      "epochs": [
        {"time": 0},
        {"time": 150, "mesh": "coating_cracked.ply"}
      ]
    },
    {
      "name": "Core",
      "mesh": "core.stl",
      "tint": [0.85, 0.25, 0.3]
    }
  ]
}
"""


def main():
    os.makedirs(os.path.join(HERE, "textures"), exist_ok=True)
    verts, uvs, tris = sphere(1.0, 16, 8)
    write_obj(os.path.join(HERE, "paint.obj"), verts, uvs, tris, "Paint")
    eroded, _, _ = sphere(0.97, 16, 8, wobble=0.02)
    write_obj(os.path.join(HERE, "paint_eroded.obj"), eroded, uvs, tris, "Paint")
    coating, _, coating_tris = sphere(0.9, 16, 8)
    write_ply(os.path.join(HERE, "coating.ply"), coating, coating_tris)
    cracked, _, cracked_tris = sphere(0.88, 12, 6)
    write_ply(os.path.join(HERE, "coating_cracked.ply"), cracked, cracked_tris)
    core, _, core_tris = sphere(0.75, 12, 6)
    write_stl(os.path.join(HERE, "core.stl"), core, core_tris, "Core")

    t = os.path.join(HERE, "textures")
    png(os.path.join(t, "paint_color.png"), 8, 8, lambda x, y: (200, 90 + 10 * x, 40) if (x + y) % 4 else (20, 20, 20))
    png(os.path.join(t, "paint_color_faded.png"), 8, 8, lambda x, y: (220, 180, 150) if (x + y) % 4 else (120, 110, 100))
    png(os.path.join(t, "paint_normal.png"), 8, 8, lambda x, y: (128 + 8 * (x - 4), 128, 250))
    png(os.path.join(t, "paint_roughness.png"), 8, 8, lambda x, y: (100 + 10 * y,) * 3)
    png(os.path.join(t, "paint_metallic.png"), 8, 8, lambda x, y: (0,) * 3)
    png(os.path.join(t, "paint_occlusion.png"), 8, 8, lambda x, y: (255 - 5 * abs(x - 4),) * 3)
    png(os.path.join(t, "coating_height.png"), 8, 8, lambda x, y: (int(127.5 + 127.5 * math.sin(x * math.pi / 4)),),
        channels=1)
    with open(os.path.join(HERE, "manifest.json"), "w", encoding="utf-8") as out:
        out.write(MANIFEST)


if __name__ == "__main__":
    main()

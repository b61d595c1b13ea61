#!/usr/bin/env python3
"""The paper's Figure 5 a-e as plots of our own benchmark results.

    .venv/bin/python scripts/plot_benchmarks.py [--benchmarks BENCHMARKS.md] [--out docs/figures]

Reads the native renderer's tables from BENCHMARKS.md (written from bench/bench_render's
output) by their header rows. Cells read "wall ms (CPU ms of both threads)"; the machine was
shared while the benchmarks ran, so the plots show the CPU time per frame (the figure that does
not depend on the load) where a cell has one, else the wall time, with the machine named on
every plot. Fails with a message naming the missing table.
"""

import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

MACHINE = "Strata native CPU renderer, 1024 x 1024; 2-core x86-64, 24 GiB, Debian bookworm, no GPU (shared: CPU time shown)"


def tables(text):
    """Every markdown table in ``text`` as (header cells, rows of cells)."""
    found, lines = [], text.splitlines()
    i = 0
    while i < len(lines):
        if lines[i].startswith("|") and i + 1 < len(lines) and set(lines[i + 1].replace("|", "").strip()) <= set("-: "):
            header = [c.strip() for c in lines[i].strip().strip("|").split("|")]
            rows, i = [], i + 2
            while i < len(lines) and lines[i].startswith("|"):
                rows.append([c.strip() for c in lines[i].strip().strip("|").split("|")])
                i += 1
            found.append((header, rows))
        else:
            i += 1
    return found


def table(all_tables, first_columns):
    """The first table whose leading header cells start with ``first_columns``."""
    for header, rows in all_tables:
        if len(header) >= len(first_columns) and all(h.startswith(c) for h, c in zip(header, first_columns)):
            return header, rows
    sys.exit(f"plot_benchmarks: BENCHMARKS.md has no table starting with columns {first_columns}; "
             "run bench_render and record its output there")


def number(cell):
    return float(cell.replace(",", "").replace("%", "").replace("×", "").split()[0])


def frame_ms(cell):
    """CPU ms from "wall (cpu)", or the plain number."""
    if "(" in cell:
        return float(cell.split("(")[1].split(")")[0].replace(",", ""))
    return number(cell)


def column(header, name):
    return header.index(name)


MS_LABEL = "CPU time per frame (ms, both threads)"


def finish(ax, title, path):
    ax.set_title(title, fontsize=11)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.figure.text(0.01, 0.01, MACHINE, fontsize=7, color="0.35")
    ax.figure.tight_layout(rect=(0, 0.03, 1, 1))
    ax.figure.savefig(path, dpi=110)
    plt.close(ax.figure)
    print(f"plot_benchmarks: wrote {path}")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--benchmarks", default="BENCHMARKS.md")
    parser.add_argument("--out", default=os.path.join("docs", "figures"))
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    with open(args.benchmarks, encoding="utf-8") as handle:
        found = tables(handle.read())

    # 5a: triangles x coverage
    header, rows = table(found, ["triangles", "coverage", "fragments"])
    fig, ax = plt.subplots(figsize=(6, 4))
    for name, key in (("per-layer", "per-layer"), ("A-buffer", "A-buffer")):
        for triangles in dict.fromkeys(r[0] for r in rows):
            points = [(number(r[1]), frame_ms(r[column(header, key)])) for r in rows if r[0] == triangles]
            ax.plot(*zip(*points), marker="o", linestyle="-" if key == "per-layer" else "--",
                    label=f"{triangles} triangles, {name}")
    ax.set_xlabel("screen coverage (%)")
    ax.set_ylabel(MS_LABEL)
    finish(ax, "Figure 5a: rendering performance per object and screen population", os.path.join(args.out, "figure5a_coverage.png"))

    # 5b: layers
    header, rows = table(found, ["layers", "triangles"])
    fig, ax = plt.subplots(figsize=(6, 4))
    layers = [number(r[0]) for r in rows]
    for key in ("per-layer", "A-buffer"):
        ax.plot(layers, [frame_ms(r[column(header, key)]) for r in rows], marker="o", label=key)
    ax.set_xlabel("layers")
    ax.set_ylabel(MS_LABEL)
    ax.set_xticks(layers)
    finish(ax, "Figure 5b: performance for multiple layer visualization", os.path.join(args.out, "figure5b_layers.png"))

    # 5c / 5d / 5e: shading and alpha blending, per level of detail
    header, rows = table(found, ["triangles", "per-layer geometry"])
    names = [r[0] for r in rows]
    x = range(len(names))

    def bars(title, series, path):
        fig, ax = plt.subplots(figsize=(6, 4))
        width = 0.8 / len(series)
        for i, (label, key) in enumerate(series):
            ax.bar([v + i * width for v in x], [frame_ms(r[column(header, key)]) for r in rows], width,
                   label=label)
        ax.set_xticks([v + width * (len(series) - 1) / 2 for v in x])
        ax.set_xticklabels(names)
        ax.set_xlabel("triangles (3 layers, 100 % coverage)")
        ax.set_ylabel(MS_LABEL)
        finish(ax, title, path)

    bars("Figure 5c: multiple layer performance without PBR",
         [("per-layer, geometry", "per-layer geometry"), ("A-buffer, geometry", "A-buffer geometry")],
         os.path.join(args.out, "figure5c_without_pbr.png"))
    bars("Figure 5d: PBR cost (layer view, geometry vs PBR)",
         [("per-layer, geometry", "per-layer geometry"), ("per-layer, PBR", "per-layer PBR"),
          ("A-buffer, PBR", "A-buffer PBR")],
         os.path.join(args.out, "figure5d_pbr.png"))
    bars("Figure 5e: alpha blending vs the layer view (PBR)",
         [("layer view, per-layer", "per-layer PBR"), ("alpha blending", "alpha blend PBR")],
         os.path.join(args.out, "figure5e_alpha_blending.png"))


if __name__ == "__main__":
    main()

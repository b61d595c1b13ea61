# SPDX-License-Identifier: GPL-3.0-or-later
"""Measuring the strata without Blender: statistics, the JSON report, colour maps, the legend and
the histogram PNG. No ``bpy`` here (tested with plain Python); ``measure_ops`` reads and writes
the scene.

Values arrive in scene units, one per vertex, NaN where there is none (a normal ray that hit
nothing); the report and the pictures show millimetres, through the export's unit scale
(``scene.unit_settings.scale_length * 1000`` millimetres per scene unit).
"""

import json
import math
import os
import struct
import zlib

# --- colour maps (sRGB bytes at 17 even steps, matplotlib's tables; linear between them)

# viridis: perceptually uniform, for thickness (a quantity from 0 up)
VIRIDIS = ((68, 1, 84), (72, 24, 106), (71, 45, 123), (66, 64, 134), (59, 82, 139), (51, 99, 141), (44, 114, 142),
           (38, 130, 142), (33, 145, 140), (31, 160, 136), (40, 174, 128), (63, 188, 115), (94, 201, 98),
           (132, 212, 75), (173, 220, 48), (216, 226, 25), (253, 231, 37))
# RdBu: diverging about 0, for change (red: material lost, inside the reference; blue: gained)
RDBU = ((103, 0, 31), (150, 15, 39), (187, 42, 52), (210, 88, 73), (229, 131, 104), (245, 172, 139), (251, 206, 183),
        (251, 230, 218), (246, 247, 247), (222, 235, 242), (192, 220, 235), (152, 200, 224), (104, 171, 208),
        (62, 140, 191), (40, 112, 177), (21, 80, 141), (5, 48, 97))
COLOR_MAPS = {"THICKNESS": VIRIDIS, "CHANGE": RDBU}
NO_VALUE = (128, 128, 128)  # vertices without a value (no hit; a layer that was not measured)
MAP_WIDTH = 256

ATTRIBUTES = {"THICKNESS": "strata_thickness", "CHANGE": "strata_change"}
NORMAL_ATTRIBUTE = "strata_thickness_normal"


def color_at(kind, t):
    """The sRGB byte colour of the map of ``kind`` at t in [0, 1] (clamped)."""
    table = COLOR_MAPS[kind]
    x = min(max(t, 0.0), 1.0) * (len(table) - 1)
    i = min(int(x), len(table) - 2)
    f = x - i
    return tuple(round(a + (b - a) * f) for a, b in zip(table[i], table[i + 1]))


def color_map(kind, width=MAP_WIDTH):
    """``width`` sRGB byte colours spanning the map, first and last at the range's ends."""
    return [color_at(kind, i / (width - 1)) for i in range(width)]


def map_image_pixels(kind, width=MAP_WIDTH):
    """The colour-map image the MEASURE shading samples (``width`` x 2, RGBA floats as Blender's
    Image.pixels holds an 8-bit sRGB image: bytes / 255, bottom row first): row 0 the map, row 1
    the no-value grey (``_strata.measure_map_uvs`` puts NaN at v = 0.75)."""
    out = []
    for color in color_map(kind, width) + [NO_VALUE] * width:
        out.extend((color[0] / 255.0, color[1] / 255.0, color[2] / 255.0, 1.0))
    return out


# --- statistics


def percentile(ordered, q):
    """The q-th percentile (0..100) of sorted values, linear between ranks (numpy's default)."""
    if not ordered:
        return math.nan
    x = (len(ordered) - 1) * q / 100.0
    i = int(math.floor(x))
    j = min(i + 1, len(ordered) - 1)
    return ordered[i] + (ordered[j] - ordered[i]) * (x - i)


def statistics(values, scale=1.0):
    """The stats of one pair: vertex_count, min, p5, median, p95, max, mean (of the values that
    exist, times ``scale``) and no_hit (the NaNs). The numbers are NaN when no value exists."""
    finite = sorted(v * scale for v in values if not math.isnan(v))
    count = len(values)
    return {
        "vertex_count": count,
        "min": finite[0] if finite else math.nan,
        "p5": percentile(finite, 5),
        "median": percentile(finite, 50),
        "p95": percentile(finite, 95),
        "max": finite[-1] if finite else math.nan,
        "mean": math.fsum(finite) / len(finite) if finite else math.nan,
        "no_hit": count - len(finite),
    }


STAT_KEYS = ("min", "p5", "median", "p95", "max", "mean")


def auto_range(stats_list, kind):
    """The colour range from the stats of every pair (scene units): thickness from the smallest
    5th to the largest 95th percentile, change symmetric about 0 over the larger |5th| or |95th|
    percentile (so 0 is the diverging map's neutral middle). A range of no width is widened."""
    stats_list = [s for s in stats_list if not math.isnan(s["p5"])]
    if not stats_list:
        return (0.0, 1.0)
    lo = min(s["p5"] for s in stats_list)
    hi = max(s["p95"] for s in stats_list)
    if kind == "CHANGE":
        half = max(abs(lo), abs(hi))
        lo, hi = -half, half
    if hi - lo <= 1e-9 * max(1.0, abs(lo), abs(hi)):
        pad = max(abs(hi) * 0.05, 1e-6)
        lo, hi = lo - pad, hi + pad
    return (lo, hi)


# --- the report


def report(kind, pairs, unit_scale_mm):
    """The JSON report of a measure (a dict). ``pairs``: dicts with 'layer', 'reference' and, per
    measured attribute name, its stats in scene units; stats become millimetres here."""
    out_pairs = []
    for pair in pairs:
        entry = {"layer": pair["layer"], "reference": pair["reference"]}
        for key, stats in pair["stats"].items():
            entry[key] = {k: (v * unit_scale_mm if k in STAT_KEYS else v) for k, v in stats.items()}
        out_pairs.append(entry)
    return {"measure": kind.lower(), "unit": "mm", "unit_scale_mm": unit_scale_mm, "pairs": out_pairs}


def _finite_or_none(value):
    if isinstance(value, dict):
        return {k: _finite_or_none(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite_or_none(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None  # JSON has no NaN: a pair without any value has null stats
    return value


def write_atomically(path, data):
    """Writes bytes to ``path`` through a temporary name, so a failure leaves no half-written file."""
    folder = os.path.dirname(path)
    if folder:
        os.makedirs(folder, exist_ok=True)
    temporary = path + ".partial"
    try:
        with open(temporary, "wb") as handle:
            handle.write(data)
        os.replace(temporary, path)
    except BaseException:
        if os.path.exists(temporary):
            os.remove(temporary)
        raise


def write_report(path, data):
    write_atomically(path, (json.dumps(_finite_or_none(data), indent=2) + "\n").encode("utf-8"))


def histogram_path(json_path, index, pair):
    """The histogram PNG beside the JSON: <json name>_<index>_<layer>.png (name made file-safe)."""
    stem = os.path.splitext(json_path)[0]
    safe = "".join(c if c.isalnum() or c in "-_" else "_" for c in pair["layer"])
    return f"{stem}_{index}_{safe}.png"


# --- pictures: a tiny bitmap font, PNG writing, histogram, legend

# 3 x 5 glyphs, rows top first, bits left to right
_GLYPHS = {
    "0": (7, 5, 5, 5, 7), "1": (2, 6, 2, 2, 7), "2": (7, 1, 7, 4, 7), "3": (7, 1, 7, 1, 7), "4": (5, 5, 7, 1, 1),
    "5": (7, 4, 7, 1, 7), "6": (7, 4, 7, 5, 7), "7": (7, 1, 2, 2, 2), "8": (7, 5, 7, 5, 7), "9": (7, 5, 7, 1, 7),
    ".": (0, 0, 0, 0, 2), "-": (0, 0, 7, 0, 0), "+": (0, 2, 7, 2, 0), "e": (0, 7, 7, 4, 7), " ": (0, 0, 0, 0, 0),
    "m": (0, 0, 7, 7, 5), "n": (0, 0, 6, 5, 5), "a": (0, 6, 1, 7, 7), "N": (5, 7, 7, 7, 5), ":": (0, 2, 0, 2, 0),
}


class Canvas:
    """An RGB byte picture, rows top first, for the histogram and the legend."""

    def __init__(self, width, height, background=(255, 255, 255)):
        self.width, self.height = width, height
        self.pixels = bytearray(bytes(background) * (width * height))

    def fill(self, x0, y0, x1, y1, color):
        x0, x1 = max(0, int(x0)), min(self.width, int(x1))
        y0, y1 = max(0, int(y0)), min(self.height, int(y1))
        if x1 <= x0:
            return
        row = bytes(color) * (x1 - x0)
        for y in range(y0, y1):
            start = (y * self.width + x0) * 3
            self.pixels[start : start + len(row)] = row

    def text(self, x, y, string, color=(0, 0, 0), scale=2):
        """Draws ``string`` with its top-left corner at (x, y); returns its width in pixels."""
        cursor = x
        for char in string:
            glyph = _GLYPHS.get(char, _GLYPHS[" "])
            for row, bits in enumerate(glyph):
                for column in range(3):
                    if bits & (4 >> column):
                        self.fill(cursor + column * scale, y + row * scale, cursor + (column + 1) * scale,
                                  y + (row + 1) * scale, color)
            cursor += 4 * scale
        return cursor - x

    @staticmethod
    def text_width(string, scale=2):
        return 4 * scale * len(string)

    def png(self):
        raw = b"".join(b"\x00" + bytes(self.pixels[y * self.width * 3 : (y + 1) * self.width * 3])
                       for y in range(self.height))

        def chunk(kind, body):
            return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)

        header = struct.pack(">IIBBBBB", self.width, self.height, 8, 2, 0, 0, 0)
        return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b"")


def format_value(value):
    """A value for the pictures, short: 3 significant digits, no exponent in the usual ranges."""
    if value == 0 or math.isnan(value):
        return "0"
    magnitude = abs(value)
    if 0.001 <= magnitude < 10000:
        digits = max(0, 2 - int(math.floor(math.log10(magnitude))))
        return f"{value:.{digits}f}"
    return f"{value:.2e}"


def histogram_png(values_mm, kind, value_range_mm, bins=60, width=640, height=360):
    """A histogram of one pair's values (mm) as PNG bytes: bars coloured by the colour map over
    ``value_range_mm`` (the shading's range), the range of the values on the x axis in mm, the
    largest count on the y axis, and the no-value count when there is one."""
    finite = [v for v in values_mm if not math.isnan(v)]
    canvas = Canvas(width, height)
    left, right, top, bottom = 60, width - 20, 30, height - 40
    canvas.fill(left - 2, top, left, bottom + 2, (0, 0, 0))
    canvas.fill(left - 2, bottom, right, bottom + 2, (0, 0, 0))
    lo, hi = (min(finite), max(finite)) if finite else (0.0, 1.0)
    if hi <= lo:
        lo, hi = lo - 0.5 * max(abs(lo), 1e-3), hi + 0.5 * max(abs(hi), 1e-3)
    counts = [0] * bins
    for v in finite:
        counts[min(bins - 1, int((v - lo) / (hi - lo) * bins))] += 1
    peak = max(counts) or 1
    map_lo, map_hi = value_range_mm
    bar = (right - left) / bins
    for i, n in enumerate(counts):
        centre = lo + (i + 0.5) * (hi - lo) / bins
        color = color_at(kind, (centre - map_lo) / (map_hi - map_lo) if map_hi > map_lo else 0.5)
        canvas.fill(left + i * bar, bottom - (bottom - top) * n / peak, left + (i + 1) * bar - 1, bottom, color)
    canvas.text(left, bottom + 10, format_value(lo))
    label = format_value(hi) + " mm"
    canvas.text(right - canvas.text_width(label), bottom + 10, label)
    mid = format_value((lo + hi) / 2)
    canvas.text((left + right - canvas.text_width(mid)) // 2, bottom + 10, mid)
    canvas.text(4, top - 4, str(peak))
    canvas.text(4, bottom - 10, "0")
    if len(finite) < len(values_mm):
        note = f"nan: {len(values_mm) - len(finite)}"
        canvas.text(right - canvas.text_width(note), 8, note)
    return canvas.png()


def legend_canvas(kind, value_range_mm, height=200):
    """The legend of the MEASURE shading: a vertical colour bar, the range's ends and middle in mm."""
    lo, hi = value_range_mm
    labels = [format_value(hi) + " mm", format_value((lo + hi) / 2), format_value(lo)]
    scale = 2 if height < 160 else 3  # text 10 or 15 pixels high
    bar = 8 * scale
    width = bar + 12 + max(Canvas.text_width(s, scale) for s in labels) + 10
    canvas = Canvas(width, height, background=(255, 255, 255))
    top, bottom = 10, height - 10
    for y in range(top, bottom):
        canvas.fill(6, y, 6 + bar, y + 1, color_at(kind, (bottom - 1 - y) / max(1, bottom - 1 - top)))
    glyph = 5 * scale
    for label, y in zip(labels, (top, (top + bottom - glyph) // 2, bottom - glyph)):
        canvas.text(bar + 12, y, label, scale=scale)
    return canvas


def overlay(pixels, width, height, canvas, margin=12):
    """Draws ``canvas`` into an RGBA float image (sRGB values, bottom row first, as a render's
    pixels: a list or array.array, changed in place and returned) at its top-right corner, opaque."""
    out = pixels
    x0 = max(0, width - canvas.width - margin)
    for cy in range(min(canvas.height, height - margin)):
        y = height - 1 - margin - cy  # canvas rows are top first, the image's bottom first
        if y < 0:
            break
        for cx in range(min(canvas.width, width - x0)):
            source = (cy * canvas.width + cx) * 3
            target = (y * width + x0 + cx) * 4
            for channel in range(3):
                out[target + channel] = canvas.pixels[source + channel] / 255.0
            out[target + 3] = 1.0
    return out

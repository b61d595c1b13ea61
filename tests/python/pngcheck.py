"""Just enough PNG reading for the figure tests: size, and whether the picture has content."""

import struct
import zlib


def read_png(path):
    """(width, height, decompressed scanlines) of a non-interlaced PNG."""
    with open(path, "rb") as handle:
        data = handle.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(f"{path} is not a PNG file")
    pos, width, height, idat = 8, 0, 0, b""
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos : pos + 8])
        body = data[pos + 8 : pos + 8 + length]
        if kind == b"IHDR":
            width, height = struct.unpack(">II", body[:8])
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    return width, height, zlib.decompress(idat)


def looks_drawn(path):
    """True when the image is not blank: its rows hold many different byte values and differ
    from one another (a single-colour frame has neither)."""
    width, height, raw = read_png(path)
    row = len(raw) // max(height, 1)
    rows = {raw[i : i + row] for i in range(0, len(raw), row * max(1, height // 64))}
    return len(set(raw[:: max(1, len(raw) // 200000)])) > 32 and len(rows) > 8

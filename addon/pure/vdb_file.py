# SPDX-License-Identifier: GPL-3.0-or-later
"""A check of an OpenVDB file's structure before Blender reads it (no bpy).

Blender 3.4 and 4.5 do not survive every damaged .vdb: a truncated file can abort Blender
(an OpenVDB exception nobody catches) or hang it, and the user's unsaved work is lost. So the
importer reads the file's header, metadata and grid descriptors here first, checks that every
grid's data lies inside the file and that its transform is one OpenVDB knows, and refuses
anything else with a message. The layout (OpenVDB's io/File.cc, io/Archive.cc,
io/GridDescriptor.cc): magic, format version, library version, "has grid offsets", UUID, file
metadata, grid count, then per grid a descriptor (name, type, instance parent, grid, block and
end offsets); at a grid's offset: its compression flags, metadata and transform.
"""

import os
import struct

MAGIC = 0x56444220  # " BDV"
OLDEST_VERSION, NEWEST_VERSION = 219, 229  # OpenVDB 2.0's format .. formats after OpenVDB 12's 224
NAME_SEPARATOR = "\x1e"  # a descriptor's unique name is "name\x1eN" for repeated names
MAP_TYPES = {"AffineMap", "UnitaryMap", "ScaleMap", "UniformScaleMap", "TranslationMap", "ScaleTranslateMap",
             "UniformScaleTranslateMap", "NonlinearFrustumMap"}
MOST_GRIDS, LONGEST_STRING, MOST_METADATA = 100000, 1 << 20, 1 << 16


class VdbFileError(ValueError):
    pass


class Grid:
    """One grid of the file: its name and tree type ("Tree_float_5_4_3" -> value type "float")."""

    def __init__(self, name, tree_type):
        self.name = name
        self.tree_type = tree_type
        parts = tree_type.split("_")
        self.value_type = parts[1] if len(parts) > 1 else tree_type

    @property
    def is_scalar(self):
        return self.value_type in ("float", "double", "int32", "int64", "half")

    def __repr__(self):
        return f"Grid({self.name!r}, {self.tree_type!r})"


class _Reader:
    def __init__(self, handle, size):
        self.handle, self.size, self.pos = handle, size, 0

    def take(self, count, what):
        if count < 0 or self.pos + count > self.size:
            raise VdbFileError(f"is truncated: {what} at byte {self.pos} runs past the end of the file "
                               f"({self.size} bytes)")
        data = self.handle.read(count)
        self.pos += count
        return data

    def number(self, form, what):
        return struct.unpack("<" + form, self.take(struct.calcsize(form), what))[0]

    def string(self, what):
        length = self.number("I", what)
        if length > LONGEST_STRING:
            raise VdbFileError(f"is corrupt: {what} at byte {self.pos - 4} claims {length} bytes")
        return self.take(length, what).decode("utf-8", errors="replace")

    def seek(self, offset, what):
        if not 0 <= offset <= self.size:
            raise VdbFileError(f"is truncated or corrupt: {what} at byte {offset} is outside the file ({self.size} bytes)")
        self.handle.seek(offset)
        self.pos = offset

    def metadata(self, what):
        count = self.number("i", f"{what} count")
        if not 0 <= count <= MOST_METADATA:
            raise VdbFileError(f"is corrupt: {what} claims {count} entries")
        for _ in range(count):
            name = self.string(f"{what} name")
            self.string(f"{what} '{name}' type")
            self.take(self.number("I", f"{what} '{name}' size"), f"{what} '{name}' value")


def read_grids(path):
    """The grids of an OpenVDB file, after checking its structure; VdbFileError says what is wrong."""
    try:
        size = os.path.getsize(path)
        handle = open(path, "rb")
    except OSError as error:
        raise VdbFileError(f"cannot be read ({error.strerror or error})") from None
    with handle:
        reader = _Reader(handle, size)
        if size < 8 or reader.number("q", "magic number") != MAGIC:
            raise VdbFileError("is not an OpenVDB file (no 'BDV' magic number at its start)")
        version = reader.number("I", "format version")
        if not OLDEST_VERSION <= version <= NEWEST_VERSION:
            raise VdbFileError(f"has OpenVDB format version {version}; versions {OLDEST_VERSION} to "
                               f"{NEWEST_VERSION} are read")
        reader.take(8, "library version")
        if reader.take(1, "grid offsets flag") == b"\0":
            raise VdbFileError("was written as a stream without grid offsets, which is not read")
        reader.take(36, "UUID")
        reader.metadata("file metadata")
        count = reader.number("i", "grid count")
        if not 0 <= count <= MOST_GRIDS:
            raise VdbFileError(f"is corrupt: claims {count} grids")
        grids = []
        for index in range(count):
            what = f"grid {index + 1} of {count}"
            name = reader.string(f"{what}: name").split(NAME_SEPARATOR)[0]
            tree_type = reader.string(f"{what}: type")
            instance_of = reader.string(f"{what}: instance parent")
            grid_pos, block_pos, end_pos = (reader.number("q", f"{what}: offsets") for _ in range(3))
            if not reader.pos <= grid_pos <= block_pos <= end_pos <= size:
                raise VdbFileError(f"is truncated or corrupt: grid '{name}' claims bytes {grid_pos} to {end_pos}, "
                                   f"the file has {size}")
            reader.seek(grid_pos, f"grid '{name}'")
            if version >= 222:
                reader.take(4, f"grid '{name}' compression")
            reader.metadata(f"grid '{name}' metadata")
            map_type = reader.string(f"grid '{name}' transform")
            if map_type not in MAP_TYPES:
                raise VdbFileError(f"is corrupt: grid '{name}' has an unknown transform '{map_type[:40]}'")
            if instance_of and instance_of not in (g.name for g in grids):
                raise VdbFileError(f"is corrupt: grid '{name}' is an instance of a missing grid '{instance_of}'")
            grids.append(Grid(name, tree_type))
            reader.seek(end_pos, f"the descriptor after grid '{name}'")
        if not grids:
            raise VdbFileError("holds no grid")
        return grids

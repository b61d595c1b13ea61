# SPDX-License-Identifier: GPL-3.0-or-later
"""What a layer's materials look like, read from their Principled BSDF.

For each material slot: the image (if any) and the factor of base colour, normal map,
roughness, metallic and occlusion, and a bump/height image. A single-value map read through a
Separate RGB/Color node (glTF's packed occlusion-roughness-metallic image) keeps the channel it
reads in ``<map>_channel`` (0 = R, 1 = G, 2 = B; 0 also for an image linked directly). Image pixels are read with
``foreach_get`` as float32 RGBA, bottom row first, values as Blender stores them (sRGB
bytes / 255 for 8-bit sRGB images; linear for float images), or, for an 8-bit file whose bytes
are what Blender holds (byte_exact_file), as those bytes by the native reader.
"""

from array import array

DEFAULT_BASE_COLOR = (0.8, 0.8, 0.8, 1.0)

# node types that only pass a colour through
_PASS_THROUGH = {"REROUTE"}
_SEPARATE = {"SEPRGB", "SEPARATE_COLOR", "SEPARATE_RGB"}
_CHANNEL_OF_SOCKET = {"R": 0, "Red": 0, "G": 1, "Green": 1, "B": 2, "Blue": 2}


def principled_node(material):
    """The Principled BSDF that feeds the active material output, or the first one found."""
    if material is None or not material.use_nodes or material.node_tree is None:
        return None
    nodes = material.node_tree.nodes
    for node in nodes:
        if node.type == "OUTPUT_MATERIAL" and node.is_active_output:
            surface = node.inputs.get("Surface")
            if surface is not None and surface.is_linked:
                source = surface.links[0].from_node
                if source.type == "BSDF_PRINCIPLED":
                    return source
    return next((n for n in nodes if n.type == "BSDF_PRINCIPLED"), None)


def linked_image(socket):
    """(image, channel) feeding ``socket`` through reroutes and an optional Separate RGB/Color;
    channel is None for a full colour, 0/1/2 for one channel. (None, None) when no image."""
    channel = None
    for _ in range(16):  # bounded walk: node trees can be cyclic through groups
        if socket is None or not socket.is_linked:
            return None, None
        link = socket.links[0]
        node = link.from_node
        if node.type == "TEX_IMAGE":
            return node.image, channel
        if node.type in _SEPARATE:
            channel = _CHANNEL_OF_SOCKET.get(link.from_socket.name, 0)
            socket = node.inputs[0]
        elif node.type in _PASS_THROUGH:
            socket = node.inputs[0]
        else:
            return None, None
    return None, None


def _input(node, name):
    return node.inputs.get(name) if node is not None else None


def material_maps(material):
    """The maps of one material as a plain dict (see module docstring)."""
    node = principled_node(material)
    maps = {
        "name": material.name if material is not None else "",
        "base_color": None,
        "base_color_factor": DEFAULT_BASE_COLOR,
        "normal": None,
        "normal_strength": 1.0,
        "roughness": None,
        "roughness_factor": 0.5,
        "roughness_channel": 0,
        "metallic": None,
        "metallic_factor": 0.0,
        "metallic_channel": 0,
        "occlusion": None,
        "occlusion_channel": 0,
        "height": None,
        "height_strength": 0.0,
    }
    if node is None:
        if material is not None:
            maps["base_color_factor"] = tuple(material.diffuse_color)
        return maps
    # a linked socket ignores its own value in Blender: the image alone decides (factor 1)
    base = _input(node, "Base Color")
    if base is not None:
        maps["base_color"], _ = linked_image(base)
        maps["base_color_factor"] = (1.0, 1.0, 1.0, 1.0) if maps["base_color"] else tuple(base.default_value)
    for key in ("roughness", "metallic"):
        socket = _input(node, key.capitalize())
        if socket is not None:
            maps[key], channel = linked_image(socket)
            maps[key + "_factor"] = 1.0 if maps[key] else float(socket.default_value)
            maps[key + "_channel"] = channel or 0
    normal = _input(node, "Normal")
    if normal is not None and normal.is_linked:
        source = normal.links[0].from_node
        if source.type == "NORMAL_MAP":
            maps["normal"], _ = linked_image(source.inputs.get("Color"))
            maps["normal_strength"] = float(source.inputs["Strength"].default_value)
        elif source.type == "BUMP":
            maps["height"], _ = linked_image(source.inputs.get("Height"))
            maps["height_strength"] = float(source.inputs["Strength"].default_value)
            inner = source.inputs.get("Normal")
            if inner is not None and inner.is_linked and inner.links[0].from_node.type == "NORMAL_MAP":
                maps["normal"], _ = linked_image(inner.links[0].from_node.inputs.get("Color"))
    # occlusion has no Principled input: glTF keeps it in a "glTF Settings"/"glTF Material Output" group
    for group in material.node_tree.nodes:
        if group.type == "GROUP" and group.node_tree is not None and group.node_tree.name.startswith("glTF"):
            maps["occlusion"], channel = linked_image(group.inputs.get("Occlusion"))
            maps["occlusion_channel"] = channel or 0
    return maps


def editable_principled(obj, make_material):
    """(node tree, Principled BSDF) of each of ``obj``'s materials that has one, for code that
    wires new maps in. An object without materials first gets ``make_material()``."""
    if not obj.material_slots or all(slot.material is None for slot in obj.material_slots):
        obj.data.materials.clear()
        obj.data.materials.append(make_material())
    for slot in obj.material_slots:
        material = slot.material
        if material is None:
            continue
        material.use_nodes = True
        tree = material.node_tree
        principled = next((n for n in tree.nodes if n.type == "BSDF_PRINCIPLED"), None)
        if principled is not None:
            yield tree, principled


NATIVE_MAPS = ("base_color", "normal", "roughness", "metallic", "occlusion")


def native_material(maps, image_entry):
    """A material_maps() dict as ``_strata.render`` takes it. ``image_entry(image)`` gives the
    image's (pixels, width, height, srgb), or None to leave the map out."""
    out = {"base_color_factor": tuple(maps["base_color_factor"])}
    for key in ("normal_strength", "roughness_factor", "metallic_factor"):
        out[key] = float(maps[key])
    for key in ("roughness_channel", "metallic_channel", "occlusion_channel"):
        out[key] = int(maps[key])
    for key in NATIVE_MAPS:
        entry = image_entry(maps[key]) if maps.get(key) is not None else None
        if entry is not None:
            out[key] = entry
    return out


def layer_materials(obj):
    """One maps dict per material slot of ``obj`` (at least one: a default material)."""
    slots = [slot.material for slot in obj.material_slots] or [None]
    return [material_maps(m) for m in slots]


def is_srgb(image):
    """True when the image's pixels are sRGB-encoded colour (not data, not float linear)."""
    if image.is_float:
        return False
    return image.colorspace_settings.name not in {"Non-Color", "Raw", "Linear", "Linear Rec.709"}


def set_color_space(image, name):
    """sRGB / Non-Color / Linear, whatever this Blender calls linear ("Linear" in 3.x,
    "Linear Rec.709" in 4.x); a name this Blender lacks leaves the image as it is."""
    available = image.colorspace_settings.bl_rna.properties["name"].enum_items.keys()
    if name == "Linear":
        name = next((n for n in ("Linear Rec.709", "Linear", "Linear CIE-XYZ D65") if n in available), "Non-Color")
    if name in available:
        image.colorspace_settings.name = name


# Blender's file formats whose 8-bit files it holds byte for byte as the native reader reads them
# (tests/blender/test_gather.py checks each against Image.pixels). There, a render or an export
# reads the file natively as bytes, a quarter of the memory of Blender's float pixels; other
# formats, packed, edited, generated or 16-bit/float images are read from Blender.
BYTE_EXACT_FORMATS = frozenset({"PNG", "TARGA", "BMP", "JPEG", "TIFF"})


def byte_exact_file(image):
    """The path of an 8-bit image's file whose bytes are exactly what Blender holds (RGBA, bottom
    row first: byte b is the float b / 255 of Image.pixels), or None where only Blender's pixels
    are right: the image is not an unedited file on disk, Blender changes its bytes on load
    (premultiplied or ignored alpha), or it is not an 8-bit image of BYTE_EXACT_FORMATS."""
    if image.source != "FILE" or image.packed_file is not None or image.is_dirty:
        return None
    if image.alpha_mode not in {"STRAIGHT", "CHANNEL_PACKED"}:
        return None
    width, height = image.size  # loads the image, as image_pixels does: its format and depth
    if width == 0 or height == 0 or image.is_float or image.file_format not in BYTE_EXACT_FORMATS:
        return None
    return image.filepath_from_user()


def image_pixels(image):
    """(pixels, width, height): float32 RGBA, bottom row first. Raises ValueError with a clear
    message when the image has no pixels (missing file, failed load)."""
    width, height = image.size  # reading the size loads the image if needed
    if width == 0 or height == 0:
        where = image.filepath or image.name
        raise ValueError(f"image '{image.name}' has no pixels (file missing or unreadable: {where})")
    pixels = array("f", [0.0]) * (width * height * 4)
    image.pixels.foreach_get(pixels)
    return pixels, width, height

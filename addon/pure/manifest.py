# SPDX-License-Identifier: GPL-3.0-or-later
"""The layered-artifact manifest (docs/manifest.md, docs/manifest.schema.json) without Blender.

``load(path)`` reads the JSON file, checks every field, resolves every path against the
manifest's folder (a path that leaves the folder, by ``..``, an absolute path or a symbolic
link, is refused) and checks that each named file exists and has a known type. The result is a
``Plan``: plain data that ``importer.py`` turns into Blender objects. Any problem raises
``ManifestError`` with one message that names the field (``layers[1].textures.normal``), before
anything is created in Blender.

This module never imports bpy and has no package-relative imports, so it is tested with plain
Python as well as inside Blender.
"""

import json
import math
import os
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

VERSION = 1
MAX_LAYERS = 64  # the layer model's limit (layers.MAX_LAYERS)
MAX_EPOCHS = 256
MAX_MANIFEST_BYTES = 4 * 1024 * 1024

# metres per unit: the scene scale the importer converts to
UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "um": 1e-6, "in": 0.0254, "ft": 0.3048}

MESH_FORMATS = {".obj": "OBJ", ".ply": "PLY", ".stl": "STL", ".gltf": "GLTF", ".glb": "GLTF"}
IMAGE_EXTENSIONS = {".png", ".jpg", ".jpeg", ".tif", ".tiff", ".exr", ".hdr", ".tga", ".bmp", ".webp"}

MAPS = ("base_color", "normal", "roughness", "metallic", "occlusion", "height")
COLOR_SPACES = ("sRGB", "Non-Color", "Linear")
DEFAULT_COLOR_SPACE = {m: ("sRGB" if m == "base_color" else "Non-Color") for m in MAPS}

_TOP_KEYS = {"strata_manifest", "name", "unit", "up_axis", "epoch_label", "layers"}
_LAYER_KEYS = {"name", "mesh", "textures", "height_to_normal", "normal_strength", "bump_strength", "tint",
               "tint_strength", "highlight", "epochs"}
_EPOCH_KEYS = {"time", "mesh", "textures"}
_TEXTURE_KEYS = {"path", "color_space"}
_H2N_KEYS = {"size", "height_scale", "strength"}


class ManifestError(ValueError):
    """A manifest that cannot be imported; the message names the field and what is wrong."""


@dataclass
class TexturePlan:
    path: str  # absolute, inside the manifest's folder
    color_space: str  # one of COLOR_SPACES


@dataclass
class HeightToNormal:
    size: Tuple[float, float]  # physical extent of the height map on the surface, manifest units
    height_scale: float  # height of a pixel value of 1.0, manifest units
    strength: float


@dataclass
class EpochPlan:
    time: float
    mesh: Optional[str] = None
    mesh_format: Optional[str] = None
    textures: Dict[str, TexturePlan] = field(default_factory=dict)


@dataclass
class LayerPlan:
    name: str
    mesh: str
    mesh_format: str
    textures: Dict[str, TexturePlan] = field(default_factory=dict)
    height_to_normal: Optional[HeightToNormal] = None
    normal_strength: float = 1.0
    bump_strength: float = 1.0
    tint: Optional[Tuple[float, float, float]] = None
    tint_strength: float = 0.0
    highlight: bool = False
    epochs: List[EpochPlan] = field(default_factory=list)


@dataclass
class Plan:
    path: str  # the manifest file
    folder: str
    name: str
    unit: str
    unit_scale: float  # metres per manifest unit
    up_axis: str
    epoch_label: str
    layers: List[LayerPlan]

    def files(self):
        """Every file the import reads (meshes and images), each once, in manifest order."""
        seen = []
        for layer in self.layers:
            for path in [layer.mesh] + [t.path for t in layer.textures.values()]:
                if path not in seen:
                    seen.append(path)
            for epoch in layer.epochs:
                for path in ([epoch.mesh] if epoch.mesh else []) + [t.path for t in epoch.textures.values()]:
                    if path not in seen:
                        seen.append(path)
        return seen


# --- field checks: each raises ManifestError naming `where`


def _fail(where, message):
    raise ManifestError(f"{where}: {message}")


def _type_name(value):
    return {dict: "an object", list: "a list", str: "a string", bool: "true/false", type(None): "null"}.get(
        type(value), "a number" if isinstance(value, (int, float)) else type(value).__name__
    )


def _object(value, where, allowed, required=()):
    if not isinstance(value, dict):
        _fail(where, f"must be an object, got {_type_name(value)}")
    unknown = sorted(set(value) - allowed)
    if unknown:
        _fail(f"{where}.{unknown[0]}" if where else unknown[0],
              f"unknown key (allowed: {', '.join(sorted(allowed))})")
    for key in required:
        if key not in value:
            _fail(f"{where}.{key}" if where else key, "is required")
    return value


def _string(value, where, allow_empty=False):
    if not isinstance(value, str):
        _fail(where, f"must be a string, got {_type_name(value)}")
    if not allow_empty and not value.strip():
        _fail(where, "must not be empty")
    return value


def _number(value, where, low=None, high=None, low_open=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        _fail(where, f"must be a number, got {_type_name(value)}")
    value = float(value)
    if not math.isfinite(value):
        _fail(where, "must be a finite number")
    if low is not None and (value < low or (low_open and value <= low)):
        _fail(where, f"must be {'greater than' if low_open else 'at least'} {low:g}, got {value:g}")
    if high is not None and value > high:
        _fail(where, f"must be at most {high:g}, got {value:g}")
    return value


def _boolean(value, where):
    if not isinstance(value, bool):
        _fail(where, f"must be true or false, got {_type_name(value)}")
    return value


def resolve_path(folder, relative, where):
    """The absolute path of ``relative`` (a path written in the manifest) inside ``folder``.

    Refused: absolute paths (also Windows drive and UNC forms), ``..`` that leaves the folder,
    and paths that leave it through a symbolic link. Backslashes count as separators."""
    _string(relative, where)
    text = relative.replace("\\", "/")
    if text.startswith("/") or (len(text) > 1 and text[1] == ":") or os.path.isabs(relative):
        _fail(where, f"'{relative}' is an absolute path; paths must be relative to the manifest's folder")
    if "\0" in text:
        _fail(where, "contains a NUL character")
    root = os.path.realpath(folder)
    joined = os.path.normpath(os.path.join(root, *text.split("/")))
    if os.path.commonpath([root, joined]) != root:
        _fail(where, f"'{relative}' leaves the manifest's folder; files must be inside it")
    real = os.path.realpath(joined)
    if os.path.commonpath([root, real]) != root:
        _fail(where, f"'{relative}' is a link that leads outside the manifest's folder")
    return real


def _existing_file(folder, relative, where, extensions, kind):
    path = resolve_path(folder, relative, where)
    extension = os.path.splitext(path)[1].lower()
    if extension not in extensions:
        article = "an" if kind[0] in "aeiou" else "a"
        _fail(where, f"'{relative}' is not {article} {kind} file (expected {', '.join(sorted(extensions))})")
    if not os.path.exists(path):
        _fail(where, f"file '{relative}' does not exist")
    if not os.path.isfile(path):
        _fail(where, f"'{relative}' is not a file")
    if os.path.getsize(path) == 0:
        _fail(where, f"file '{relative}' is empty")
    return path


def _mesh(folder, value, where):
    path = _existing_file(folder, value, where, MESH_FORMATS, "mesh")
    return path, MESH_FORMATS[os.path.splitext(path)[1].lower()]


def _textures(folder, value, where):
    _object(value, where, set(MAPS))
    out = {}
    for key in MAPS:
        if key not in value:
            continue
        item, here = value[key], f"{where}.{key}"
        if isinstance(item, str):
            item = {"path": item}
        _object(item, here, _TEXTURE_KEYS, required=("path",))
        where_path = here if isinstance(value[key], str) else f"{here}.path"
        path = _existing_file(folder, item["path"], where_path, IMAGE_EXTENSIONS, "image")
        space = item.get("color_space", DEFAULT_COLOR_SPACE[key])
        if space not in COLOR_SPACES:
            _fail(f"{here}.color_space", f"must be one of {', '.join(COLOR_SPACES)}, got {space!r}")
        out[key] = TexturePlan(path, space)
    return out


def _height_to_normal(value, where):
    _object(value, where, _H2N_KEYS, required=("size",))
    size = value["size"]
    if not isinstance(size, list) or len(size) != 2:
        _fail(f"{where}.size", "must be a list of two numbers [width, height] in the manifest's unit")
    size = tuple(_number(size[i], f"{where}.size[{i}]", 0.0, low_open=True) for i in range(2))
    scale = _number(value.get("height_scale", 1.0), f"{where}.height_scale", 0.0, low_open=True)
    strength = _number(value.get("strength", 1.0), f"{where}.strength", 0.0, 1000.0)
    return HeightToNormal(size, scale, strength)


def _epochs(folder, value, where):
    if not isinstance(value, list):
        _fail(where, f"must be a list, got {_type_name(value)}")
    if len(value) > MAX_EPOCHS:
        _fail(where, f"has {len(value)} epochs; at most {MAX_EPOCHS} are supported")
    epochs = []
    for i, item in enumerate(value):
        here = f"{where}[{i}]"
        _object(item, here, _EPOCH_KEYS, required=("time",))
        time = _number(item["time"], f"{here}.time")
        if epochs and time <= epochs[-1].time:
            _fail(f"{here}.time", f"must be greater than the previous epoch's time ({epochs[-1].time:g})")
        epoch = EpochPlan(time)
        if "mesh" in item:
            epoch.mesh, epoch.mesh_format = _mesh(folder, item["mesh"], f"{here}.mesh")
            if epoch.mesh_format == "GLTF":
                _fail(f"{here}.mesh", "epoch meshes must be OBJ, PLY or STL (one mesh per file)")
        if "textures" in item:
            epoch.textures = _textures(folder, item["textures"], f"{here}.textures")
        epochs.append(epoch)
    return epochs


def _layer(folder, value, where):
    _object(value, where, _LAYER_KEYS, required=("name", "mesh"))
    layer = LayerPlan(_string(value["name"], f"{where}.name"), *_mesh(folder, value["mesh"], f"{where}.mesh"))
    if "textures" in value:
        layer.textures = _textures(folder, value["textures"], f"{where}.textures")
    if "height_to_normal" in value:
        layer.height_to_normal = _height_to_normal(value["height_to_normal"], f"{where}.height_to_normal")
        if "height" not in layer.textures:
            _fail(f"{where}.height_to_normal", "needs a height map in textures.height")
        if "normal" in layer.textures:
            _fail(f"{where}.height_to_normal", "would replace textures.normal; give one or the other")
    layer.normal_strength = _number(value.get("normal_strength", 1.0), f"{where}.normal_strength", 0.0, 10.0)
    layer.bump_strength = _number(value.get("bump_strength", 1.0), f"{where}.bump_strength", 0.0, 1.0)
    if "tint" in value:
        tint = value["tint"]
        if not isinstance(tint, list) or len(tint) != 3:
            _fail(f"{where}.tint", "must be a list of three numbers [r, g, b] between 0 and 1")
        layer.tint = tuple(_number(c, f"{where}.tint[{i}]", 0.0, 1.0) for i, c in enumerate(tint))
    layer.tint_strength = _number(value.get("tint_strength", 0.0), f"{where}.tint_strength", 0.0, 1.0)
    layer.highlight = _boolean(value.get("highlight", False), f"{where}.highlight")
    if "epochs" in value:
        layer.epochs = _epochs(folder, value["epochs"], f"{where}.epochs")
        if layer.height_to_normal is None:
            for i, epoch in enumerate(layer.epochs):
                if "normal" in epoch.textures and "normal" not in layer.textures:
                    _fail(f"{where}.epochs[{i}].textures.normal", "needs textures.normal on the layer itself")
        for i, epoch in enumerate(layer.epochs):
            for key in epoch.textures:
                if key not in layer.textures:
                    _fail(f"{where}.epochs[{i}].textures.{key}",
                          f"the layer has no textures.{key} to age from; give it on the layer too")
    return layer


def parse(data, folder, path="<manifest>"):
    """A Plan from already-decoded JSON ``data`` whose relative paths resolve in ``folder``."""
    _object(data, "", _TOP_KEYS, required=("strata_manifest", "name", "layers"))
    version = data["strata_manifest"]
    if isinstance(version, bool) or not isinstance(version, int):
        _fail("strata_manifest", f"must be the format version number {VERSION}, got {_type_name(version)}")
    if version != VERSION:
        _fail("strata_manifest", f"version {version} is not supported by this Strata (it reads version {VERSION})")
    name = _string(data["name"], "name")
    unit = data.get("unit", "m")
    if unit not in UNITS:
        _fail("unit", f"must be one of {', '.join(UNITS)}, got {unit!r}")
    up_axis = data.get("up_axis", "Z")
    if up_axis not in ("Y", "Z"):
        _fail("up_axis", f"must be 'Y' or 'Z', got {up_axis!r}")
    epoch_label = _string(data.get("epoch_label", "epoch"), "epoch_label")
    layers = data["layers"]
    if not isinstance(layers, list):
        _fail("layers", f"must be a list, got {_type_name(layers)}")
    if not layers:
        _fail("layers", "must name at least one layer")
    if len(layers) > MAX_LAYERS:
        _fail("layers", f"has {len(layers)} layers; Strata supports up to {MAX_LAYERS}")
    plans = []
    for i, item in enumerate(layers):
        plan = _layer(folder, item, f"layers[{i}]")
        if any(p.name == plan.name for p in plans):
            _fail(f"layers[{i}].name", f"'{plan.name}' is used by another layer; layer names must be unique")
        plans.append(plan)
    return Plan(path, folder, name, unit, UNITS[unit], up_axis, epoch_label, plans)


def load(path):
    """Read and check the manifest file at ``path``; returns a Plan or raises ManifestError."""
    if not path:
        raise ManifestError("no manifest file given")
    path = os.path.abspath(path)
    if not os.path.isfile(path):
        raise ManifestError(f"manifest '{path}' does not exist")
    if os.path.getsize(path) > MAX_MANIFEST_BYTES:
        limit = MAX_MANIFEST_BYTES // 1024 // 1024
        raise ManifestError(f"manifest '{os.path.basename(path)}' is larger than {limit} MiB")
    try:
        with open(path, "rb") as handle:
            text = handle.read().decode("utf-8")
    except UnicodeDecodeError as error:
        raise ManifestError(f"manifest '{os.path.basename(path)}' is not UTF-8 text: {error}") from None
    except OSError as error:
        raise ManifestError(f"manifest '{os.path.basename(path)}' cannot be read: {error.strerror}") from None
    try:
        data = json.loads(text, parse_constant=_refuse_constant)
    except json.JSONDecodeError as error:
        raise ManifestError(f"manifest '{os.path.basename(path)}' is not valid JSON: {error.msg} "
                            f"at line {error.lineno}, column {error.colno}") from None
    return parse(data, os.path.dirname(path), path)


def _refuse_constant(name):
    raise ManifestError(f"manifest: {name} is not a number JSON allows")


# --- epochs: the weights the aging browser uses (also without Blender)


def hat_weights(times, t):
    """Piecewise-linear interpolation weights of the states at ``times`` (increasing) for time ``t``:
    one weight per state, summing to 1, at most two non-zero; clamped outside the range."""
    n = len(times)
    weights = [0.0] * n
    if n == 0:
        return weights
    if t <= times[0]:
        weights[0] = 1.0
    elif t >= times[-1]:
        weights[-1] = 1.0
    else:
        k = max(i for i in range(n - 1) if times[i] <= t)
        f = (t - times[k]) / (times[k + 1] - times[k])
        weights[k], weights[k + 1] = 1.0 - f, f
    return weights


def hat_expression(times, k, variable="e"):
    """A driver expression (Blender's simple expressions: no Python needed) for the weight of
    state ``k`` of ``times`` as a function of ``variable``; equal to hat_weights(times, e)[k]."""
    times = [float(t) for t in times]
    n = len(times)
    if n == 1:
        return "1.0"

    def minus(a, b):  # "a - b" for a variable or number a and a number b, without "- -"
        return f"({a} + {-b!r})" if b < 0 else f"({a} - {b!r})"

    rising = f"{minus(variable, times[k - 1])} / {times[k] - times[k - 1]!r}" if k > 0 else None
    falling = f"({times[k + 1]!r} - {variable}) / {times[k + 1] - times[k]!r}" if k + 1 < n else None
    if rising and falling:
        return f"max(0.0, min({rising}, {falling}))"
    return f"max(0.0, min(1.0, {rising or falling}))"


def nearest_state(times, t):
    """Index of the state whose time is nearest to ``t`` (the earlier one on a tie)."""
    return min(range(len(times)), key=lambda i: (abs(times[i] - t), i))

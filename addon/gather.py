# SPDX-License-Identifier: GPL-3.0-or-later
"""The one scene gatherer: Blender's layers as the native core takes them.

Every consumer reads the scene here, under the same rules: Render Layer View (render.py), the
live view's GPU side (viewport/gpu_view.py: which images, maps, tint and RTI a layer uses) and
its CPU fallback (viewport/cpu_view.py, the GPU-equals-CPU tests' reference), and the print
export (export.py). Meshes come from bridge.mesh_arrays, maps from the Principled BSDF
(pure/materials.py) or the Measure shading (measure_ops), the RTI from rti.layer_input.

What cannot be read is treated alike everywhere, by who is asking:

- **A render or an export refuses** (``GatherError``) when a layer's image has no pixels (a
  missing or corrupt file) or its RTI coefficient images cannot be read; the message names the
  layer and the image. A file that silently lacks a texture the scene shows would be wrong.
- **The live view draws on** (``lenient=True``): the layer is shaded without that map, or without
  its RTI, and ``notes`` says which, for the panel. One missing file must not blank the view.
- **A tint** is always passed with its strength; a strength of 0 tints nothing (the native
  renderer and the shader both skip it), so both views and the render take the same inputs.
- **An 8-bit image file** (materials.byte_exact_file) reaches the native core as its bytes, read
  natively: what Blender holds for it, at a quarter of the memory of its float pixels, and the
  same render to the bit. The GPU view takes Blender's float pixels (``float_pixels``): GPU
  textures are made from floats.

Render Layer View keeps what it read between renders (``Store``): the gathered meshes and image
pixels stay until a depsgraph update says the object, its mesh or the image changed (the same
updates the live view re-uploads on), or a frame change, undo or file load; a second render of
an unchanged scene reads nothing again.
"""

from concurrent.futures import ThreadPoolExecutor

import bpy
from bpy.app.handlers import persistent

from . import _strata, bridge, measure_ops, rti
from .pure import materials


class GatherError(Exception):
    """A layer's data that a render or an export cannot use; the message names the layer and what."""


def _user_visible(obj):
    """Whether the user shows the object (call it outside any 3D View: see visible_layers)."""
    try:
        return obj.visible_get()
    except RuntimeError:  # not in the view layer
        return False


def visible_layers(scene):
    """The layer objects the views and the render draw, outermost first: marked as layers and
    shown by the user."""
    # Object.visible_get() answers for the context's 3D View, whose local view (the layer view's
    # own) leaves the layers out: ask outside any area, where it is the view layer's visibility
    context = bpy.context
    if context.area is None:
        return [o for o in bridge.layer_objects(scene) if _user_visible(o)]
    with context.temp_override(area=None, region=None):
        return [o for o in bridge.layer_objects(scene) if _user_visible(o)]


def object_key(data):
    """A key of an (original) object or image, never reused for another in this session (a
    pointer may be, once the first is deleted)."""
    return getattr(data, "session_uid", None) or data.as_pointer()


# --- what is kept between renders


# image pixels are kept (an 8-bit file's bytes, or Blender's float32 pixels: 64 or 256 MB for a
# 4096 x 4096 image) up to this much, the most recently used first; meshes are always kept
KEEP_IMAGE_BYTES = 256 * 2**20


def _read_file_bytes(path):
    """The native reader's (pixels, width, height) of an 8-bit image file, or None (another
    depth, or a file it cannot read: Blender read it, and its pixels decide)."""
    try:
        return _strata.read_image_bytes(path)
    except _strata.Error:
        return None


def native_pixels(image, *, floats=False, read_file=_read_file_bytes):
    """(pixels, width, height) of an image as the native core takes it: the file's bytes where
    they are exactly what Blender holds (materials.byte_exact_file; ``read_file(path)`` reads
    them, or gives what a helper thread read), else Blender's float32 pixels; ``floats``: always
    the latter (what a GPU texture is made from). Raises ValueError (materials.image_pixels) when
    the image has no pixels."""
    path = None if floats else materials.byte_exact_file(image)
    read = read_file(path) if path is not None else None
    if read is not None and read[1:] == tuple(image.size):  # (a file changed since Blender read it: Blender's)
        return read
    return materials.image_pixels(image)


class Store:
    """Meshes and image pixels read for earlier renders, dropped on the depsgraph updates that
    change them (module handlers below). Meshes are keyed by object and the bridge options,
    checked against the object's mesh and world matrix; images by the image, checked against its
    size, up to KEEP_IMAGE_BYTES."""

    def __init__(self):
        self.meshes = {}  # (object key, uvs, normals) -> (mesh pointer, matrix, mesh dict)
        self.images = {}  # image key -> (size, pixels, width, height)

    def clear(self):
        self.meshes.clear()
        self.images.clear()

    def drop_object(self, key):
        for entry in [k for k in self.meshes if k[0] == key]:
            del self.meshes[entry]

    def drop_mesh(self, mesh_pointer):
        for entry in [k for k, v in self.meshes.items() if v[0] == mesh_pointer]:
            del self.meshes[entry]

    def kept_mesh(self, obj, uvs, normals):
        """The mesh dict read for ``obj`` before, or None (never read, or changed since)."""
        kept = self.meshes.get((object_key(obj), uvs, normals))
        unchanged = kept is not None and kept[0] == obj.data.as_pointer()
        if unchanged and kept[1] == tuple(bridge.matrix_rows(obj.matrix_world)):
            return dict(kept[2])  # a new dict: callers may replace an entry (Measure's UVs)
        return None

    def keep_mesh(self, obj, uvs, normals, mesh):
        matrix = tuple(bridge.matrix_rows(obj.matrix_world))
        self.meshes[(object_key(obj), uvs, normals)] = (obj.data.as_pointer(), matrix, mesh)
        return dict(mesh)

    def _kept_image_bytes(self):
        return sum(memoryview(kept[1]).nbytes for kept in self.images.values())

    def has_pixels(self, image):
        kept = self.images.get(object_key(image))
        return kept is not None and kept[0] == tuple(image.size)

    def pixels(self, image, read_file=_read_file_bytes):
        key = object_key(image)
        size = tuple(image.size)
        kept = self.images.pop(key, None)
        if kept is not None and kept[0] == size:
            self.images[key] = kept  # now the most recently used
            return kept[1:]
        entry = native_pixels(image, read_file=read_file)
        nbytes = memoryview(entry[0]).nbytes
        if nbytes <= KEEP_IMAGE_BYTES:  # the least recently used go first to make room
            while self.images and self._kept_image_bytes() + nbytes > KEEP_IMAGE_BYTES:
                del self.images[next(iter(self.images))]
            self.images[key] = (size,) + entry
        return entry


store = Store()


@persistent
def _on_depsgraph_update(_scene, depsgraph):
    for update in depsgraph.updates:
        data = update.id
        if isinstance(data, bpy.types.Object):
            if update.is_updated_geometry or update.is_updated_transform:
                store.drop_object(object_key(data.original))
        elif isinstance(data, bpy.types.Mesh):
            store.drop_mesh(data.original.as_pointer())
        elif isinstance(data, bpy.types.Image):
            store.images.pop(object_key(data.original), None)


@persistent
def _on_scene_replaced(*_args):
    store.clear()  # a frame change moves shape keys and animation; undo and loading replace the data


_HANDLERS = (
    ("depsgraph_update_post", _on_depsgraph_update),
    ("frame_change_post", _on_scene_replaced),
    ("undo_post", _on_scene_replaced),
    ("redo_post", _on_scene_replaced),
    ("load_pre", _on_scene_replaced),
)


def register():
    for name, function in _HANDLERS:
        getattr(bpy.app.handlers, name).append(function)


def unregister():
    for name, function in _HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        if function in handlers:
            handlers.remove(function)
    store.clear()


# --- one layer's inputs


def helper_threads():
    """The gatherer's helper threads (a pool for ``with``): native work without the GIL beside the
    reading from Blender, which only the calling thread may do. Two, so that a large image's
    decoding (about 0.2 s for a 4096 x 4096 PNG) does not hold up the meshes' prepare_mesh."""
    return ThreadPoolExecutor(max_workers=2, thread_name_prefix="strata-gather")


class Gatherer:
    """Reads layers for one consumer. ``lenient``: the live view's rule (what cannot be read is
    left out and noted in ``notes``); otherwise GatherError. ``keep``: read through ``store``
    (Render Layer View), else read anew and keep nothing (the GPU view keeps its own uploads).
    ``float_pixels``: images as Blender's float pixels (the GPU view makes textures of them),
    else as native_pixels gives them (8-bit files as their bytes)."""

    def __init__(self, scene, depsgraph=None, *, lenient=False, keep=False, float_pixels=False):
        self.scene = scene
        self.depsgraph = depsgraph
        self.lenient = lenient
        self.keep = keep
        self.float_pixels = float_pixels
        self.measured = measure_ops.shading_active(scene)
        self.notes = []  # lenient: "layer 'X': ..." for each thing left out
        self._pixels = {}  # image pointer -> (pixels, width, height), for this gathering
        self._file_reads = {}  # image file path -> Future of its bytes (read_image_files)
        self._rti_planes = {}  # rti.layer_input's cache: each coefficient image read once

    def _refuse_or_note(self, obj, message, consequence):
        if not self.lenient:
            raise GatherError(f"layer '{obj.name}': {message}")
        note = f"layer '{obj.name}': {message}; {consequence}"
        if note not in self.notes:
            self.notes.append(note)

    def material_maps(self, obj):
        """One maps dict (pure/materials.material_maps) per material slot of the layer, as the
        scene's shading shows it (the Measure shading's colour map, or the Principled BSDF)."""
        if self.measured:
            return measure_ops.shaded_materials(obj, self.scene)
        return materials.layer_materials(obj)

    def image_pixels(self, obj, image):
        """(pixels, width, height) of one of the layer's images, or None where the live view
        leaves an unreadable one out."""
        key = image.as_pointer()
        if key not in self._pixels:
            try:
                if self.keep and not self.float_pixels:
                    self._pixels[key] = store.pixels(image, self._read_file)
                else:
                    self._pixels[key] = native_pixels(image, floats=self.float_pixels, read_file=self._read_file)
            except ValueError as error:
                self._pixels[key] = None
                self._refuse_or_note(obj, str(error), "shown without that map")
        return self._pixels[key]

    def _read_file(self, path):
        started = self._file_reads.get(path)
        return started.result() if started is not None else _read_file_bytes(path)

    def read_image_files(self, objects, pool, maps_of=None):
        """Starts reading the byte-exact image files of the layers' materials (``maps_of(obj)``,
        by default material_maps) on ``pool``: the native reader decodes without the GIL, beside
        the mesh reading on this thread. Images read before (kept by ``store``, or in this
        gathering) are not read again."""
        if self.float_pixels:
            return
        for obj in objects:
            for maps in (maps_of or self.material_maps)(obj):
                for key in materials.NATIVE_MAPS:
                    image = maps.get(key)
                    if image is None or image.as_pointer() in self._pixels or (self.keep and store.has_pixels(image)):
                        continue
                    path = materials.byte_exact_file(image)
                    if path is not None and path not in self._file_reads:
                        self._file_reads[path] = pool.submit(_read_file_bytes, path)

    def native_materials(self, obj, layer_maps=None):
        """The layer's materials as ``_strata.render`` takes them (images as pixel tuples)."""

        def entry(image):
            read = self.image_pixels(obj, image)
            return None if read is None else read + (materials.is_srgb(image),)

        return [materials.native_material(maps, entry) for maps in layer_maps or self.material_maps(obj)]

    def rti(self, obj):
        """The layer's RTI input (rti.layer_input), or None: without RTI, in the Measure shading
        (the colour map alone), or where the live view leaves unreadable RTI images out."""
        if self.measured:
            return None
        try:
            return rti.layer_input(obj, self._rti_planes)
        except rti.RtiError as error:
            self._refuse_or_note(obj, str(error).removeprefix(f"'{obj.name}': "), "shaded without its RTI")
            return None

    def mesh(self, obj, *, uvs=True, normals=True, sources=None):
        return self.start_mesh(obj, None, uvs=uvs, normals=normals, sources=sources)()

    def start_mesh(self, obj, pool, *, uvs=True, normals=True, sources=None):
        """Reads the layer's mesh from Blender now and returns a function that gives its dict
        (bridge.mesh_arrays'); with a ``pool``, the native half runs there meanwhile. ``sources``:
        bridge.mesh_reading's (left empty for a mesh kept from before)."""
        kept = store.kept_mesh(obj, uvs, normals) if self.keep else None
        if kept is not None:
            return lambda: kept
        prepare, finish = bridge.mesh_reading(obj, self.depsgraph, uvs=uvs, normals=normals, sources=sources)
        prepared = pool.submit(prepare) if pool is not None else None

        def get():
            mesh = finish(prepared.result() if prepared is not None else prepare())
            return store.keep_mesh(obj, uvs, normals, mesh) if self.keep else mesh

        return get

    def render_layers(self, objects):
        """The layer dicts of ``_strata.render``. The image files are decoded and each mesh's
        native half (prepare_mesh) runs on a helper thread, both without the GIL, while this one
        reads the meshes from Blender."""
        with helper_threads() as pool:
            self.read_image_files(objects, pool)
            meshes = [self.start_mesh(obj, pool) for obj in objects]
            layers = []
            for obj in objects:
                layer = {
                    "name": obj.name,
                    "materials": self.native_materials(obj),
                    "highlight": bool(obj.strata.highlight),
                    "tint": tuple(obj.strata.tint),
                    "tint_strength": float(obj.strata.tint_strength),
                }
                relit = self.rti(obj)
                if relit is not None:
                    layer["rti"] = relit
                layers.append(layer)
            for obj, layer, mesh in zip(objects, layers, meshes):
                layer["mesh"] = mesh()
                if self.measured:
                    measure_ops.apply_shading(layer, obj, self.depsgraph, self.scene)
        return layers


def render_layers(scene, depsgraph, objects=None, *, lenient=False, keep=False):
    """(layers, notes): the visible layers (or ``objects``) as ``_strata.render`` takes them."""
    gatherer = Gatherer(scene, depsgraph, lenient=lenient, keep=keep)
    layers = gatherer.render_layers(visible_layers(scene) if objects is None else objects)
    return layers, gatherer.notes

# SPDX-License-Identifier: GPL-3.0-or-later
"""The live layer view in Blender's 3D Viewport (ARCHITECTURE.md §4), drawn with the ``gpu``
module and the shaders in ``shaders/``.

Per redraw, in every 3D View that has the view on (``strata.layer_view_toggle``):
  1. geometry pass: each layer with an ordinary depth test into its own slice of an array
     texture (shaded colour, facing, depth), one draw per material;
  2. resolve pass: the selection rule and the weights, one full-screen triangle, into the
     composite target (sRGB, straight alpha: the CPU renderer's kind of pixel);
  3. the composite over the viewport, depth tested against the rest of the scene.
The comparison mode draws the same layers with plain alpha blending instead of 1 and 2.

Resources (shaders, batches, textures, targets) are made on first draw, kept between
redraws, resized with the region, and rebuilt only for layers whose evaluated mesh or
material changed (depsgraph updates): orbiting re-uploads nothing. Python work per frame is
per layer and per material, never per triangle.

In each 3D View that shows the layer view, Blender's own drawing of the layers is left out with
local view (every object but the layers is in that view's local view), so the objects stay
visible everywhere else: other 3D Views, the outliner, renders. Saving leaves the local view for
the file's sake; switching off and unregistering leave it too. Nothing here touches ``gpu`` in
background mode.
"""

import time
from array import array

import bpy
from bpy.app.handlers import persistent

from . import bridge, layers, materials, measure_ops, rti
from .registration import NO_LAYERS, class_registration, poll_failed

SHADING_MODES = {"GEOMETRY": 0, "NORMAL": 1, "PBR": 2}
NEEDS_3D_VIEW = "The layer view draws in a 3D View of Blender's window (not in --background)"

# which spaces (by pointer) show the layer view, the draw handler, the GPU side
_enabled_spaces = set()
_handle = None
_renderer = None
_frame_ms = {}  # space pointer -> last frame time of the layer view
_error = None  # one clear message when the GPU path is unavailable


def is_enabled(space):
    return space is not None and space.as_pointer() in _enabled_spaces


def frame_time_ms(space):
    return _frame_ms.get(space.as_pointer()) if space is not None else None


def error_message():
    return _error


def renderer():
    """The live GPU side (None before the first draw): tests read its counters."""
    return _renderer


# --- which objects are layers, and hiding Blender's own drawing of them


def _user_visible(obj):
    """Whether the user shows the object (call it outside any 3D View: see visible_layers)."""
    try:
        return obj.visible_get()
    except RuntimeError:  # not in the view layer
        return False


def visible_layers(scene):
    """The layer objects the view draws, outermost first: marked as layers and shown by the user."""
    # Object.visible_get() answers for the context's 3D View, whose local view (the layer view's
    # own) leaves the layers out: ask outside any area, where it is the view layer's visibility
    context = bpy.context
    if context.area is None:
        return [o for o in bridge.layer_objects(scene) if _user_visible(o)]
    with context.temp_override(area=None, region=None):
        return [o for o in bridge.layer_objects(scene) if _user_visible(o)]


# Blender's own drawing of the layers is hidden per 3D View with local view (the same as the
# user's View > Local View): the layer view's space shows every object but the layers, while the
# objects' visibility (outliner eye, renders, every other 3D View) is left as the user set it.
# _owned: space pointer -> True when the layer view entered that space's local view (it leaves it
# again), False when the user was already in local view (then only the layers are taken out of
# it, and put back in when the view is switched off).
# Object.local_view_set is idempotent; Object.local_view_get is not used: in Blender 3.4 it
# answers False for objects that are in the local view.
_owned = {}


def _is_layer(obj):
    return obj.type == "MESH" and obj.strata.is_layer


def _space_areas():
    """(window, area, space) of every 3D View of every window."""
    wm = bpy.context.window_manager
    for window in getattr(wm, "windows", ()):
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                yield window, area, area.spaces.active


def _find_space(key):
    return next(((w, a, s) for w, a, s in _space_areas() if s.as_pointer() == key), (None, None, None))


def _toggle_local_view(window, area):
    """Blender's own local view toggle in ``area``, without moving the user's view: called from a
    script it does not animate, and leaving would jump back to where the view was when entering,
    so the view is put back as it is now."""
    region = next(r for r in area.regions if r.type == "WINDOW")
    r3d = area.spaces.active.region_3d
    view = (r3d.view_perspective, r3d.view_location.copy(), r3d.view_rotation.copy(), r3d.view_distance,
            r3d.view_camera_zoom, tuple(r3d.view_camera_offset))
    with bpy.context.temp_override(window=window, area=area, region=region):
        result = bpy.ops.view3d.localview(frame_selected=False)
    (r3d.view_perspective, r3d.view_location, r3d.view_rotation, r3d.view_distance, r3d.view_camera_zoom,
     r3d.view_camera_offset) = view
    return result == {"FINISHED"}


def _enter_local_view(window, area, view_layer):
    """Local view in ``area`` with every object of the view layer but the layers; False when the
    view layer shows nothing (there is then nothing to hide)."""
    objects = view_layer.objects
    selected, active = list(objects.selected), objects.active
    seed = next((o for o in objects if o.visible_get(view_layer=view_layer)), None)
    if seed is None:
        return False
    for obj in selected:
        obj.select_set(False)
    seed.select_set(True)  # the toggle takes the selection into local view; it must not be empty
    try:
        entered = _toggle_local_view(window, area)
    finally:  # the user's selection and active object are kept
        seed.select_set(False)
        for obj in selected:
            obj.select_set(True)
        objects.active = active
    return entered


def _sync_space(space, view_layer):
    """Takes the layers out of the space's local view; where the layer view owns that local view,
    every other object is in it (new objects, released layers, undo)."""
    owned = _owned.get(space.as_pointer())
    for obj in view_layer.objects:
        if _is_layer(obj):
            obj.local_view_set(space, False)
        elif owned:
            obj.local_view_set(space, True)


def _hide_layers_in(key, view_layer):
    window, area, space = _find_space(key)
    if space is None:
        return
    if key not in _owned or space.local_view is None:  # new, or the user left it: take it (again)
        _owned.pop(key, None)
        if space.local_view is not None:
            _owned[key] = False  # the user's own local view
        elif _enter_local_view(window, area, view_layer):
            _owned[key] = True
        else:
            return
    _sync_space(space, view_layer)


def _show_layers_in(key, view_layer):
    """Undoes _hide_layers_in: leaves the local view the layer view entered, or puts the layers
    back into the user's own local view."""
    owned = _owned.pop(key, None)
    window, area, space = _find_space(key)
    if space is None or space.local_view is None:
        return
    if owned:
        _toggle_local_view(window, area)
    elif owned is False:
        for obj in view_layer.objects:
            if _is_layer(obj):
                obj.local_view_set(space, True)


_syncing = False  # entering local view and local_view_set send depsgraph updates, which sync again


def sync_display(scene=None):
    """Keeps Blender's own drawing of the layers out of every 3D View that shows the layer view
    (new layers, released layers and undo included) and gives it back to the others."""
    global _syncing
    view_layer = bpy.context.view_layer
    if view_layer is None or bpy.app.background or _syncing:
        return
    _syncing = True
    try:
        for key in list(_owned):
            if key not in _enabled_spaces:
                _show_layers_in(key, view_layer)
        for key in _enabled_spaces:
            _hide_layers_in(key, view_layer)
    finally:
        _syncing = False


def restore_all():
    """Gives back every object that an earlier version of the add-on hid with hide_set (per view
    layer) and saved in a file: those files open with every object as the user left it."""
    for obj in bpy.data.objects:
        if obj.strata.view_hidden:
            try:
                obj.hide_set(obj.strata.view_saved_hide)
            except RuntimeError:
                pass  # not in the active view layer
            obj.strata.view_hidden = False


# --- the GPU side


def _key(obj):
    return getattr(obj, "session_uid", None) or obj.as_pointer()


def _shaped(values, components):
    """A flat float32 array.array as an (n, components) memoryview: GPUVertBuf.attr_fill takes
    it directly (no per-vertex Python work)."""
    view = memoryview(values).cast("B")
    return view.cast("f", (len(values) // components, components))


class _LayerGPU:
    """A layer object's GPU batches (one per material) and material parameters."""

    def __init__(self):
        self.draws = []  # (batch, material dict)
        self.geometry_dirty = True
        self.materials_dirty = True
        self.material_params = []
        self.triangles = 0
        self.mesh_pointer = 0
        self.rti_texture = None  # the RTI's coefficient planes (array texture), None without RTI
        self.rti_ubo = None


_RTI_MODES = {"STANDARD": 0, "SPECULAR": 1, "DIFFUSE_GAIN": 2, "NORMALS": 3}
_RTI_COLORS = {"RGB": 0, "LRGB": 1, "LUM": 2}


def rti_uniforms(entry, planes):
    """The StrataRti uniform block (gpu_shaders.RTI_STRUCT) of a layer's RTI: ``entry`` is
    rti.shading_parameters() plus 'basis', 'terms', 'color'; the weights come from the native
    code, so the GPU and the CPU renderer use the same numbers."""
    from . import _strata

    weights, _half = _strata.rti_weights(entry["basis"], entry["terms"], entry["light"])
    values = list(weights) + [0.0] * 3
    values += list(entry["light"]) + [float(_RTI_MODES.get(entry["mode"], 0))]
    values += [entry["kd"], entry["ks"], entry["exponent"], entry["gain"]]
    values += [1.0 if entry["basis"] == "HSH" else 0.0, float(entry["terms"]),
               float(_RTI_COLORS.get(entry["color"], 0)), float(planes)]
    return array("f", values)


class Renderer:
    """GPU resources of the layer view, shared by all 3D Views (targets per view)."""

    def __init__(self):
        import gpu

        from . import gpu_shaders

        self.gpu = gpu
        self.shaders = gpu_shaders.create_shaders()
        self.flags = gpu_shaders
        from gpu_extras.batch import batch_for_shader

        self._batch_for_shader = batch_for_shader
        self.fullscreen = batch_for_shader(
            self.shaders["resolve"], "TRIS", {"pos": ((-1.0, -1.0), (3.0, -1.0), (-1.0, 3.0))}
        )
        fmt = gpu.types.GPUVertFormat()
        fmt.attr_add(id="pos", comp_type="F32", len=3, fetch_mode="FLOAT")
        fmt.attr_add(id="nor", comp_type="F32", len=3, fetch_mode="FLOAT")
        fmt.attr_add(id="uv", comp_type="F32", len=2, fetch_mode="FLOAT")
        fmt.attr_add(id="tan", comp_type="F32", len=4, fetch_mode="FLOAT")
        self.vert_format = fmt
        self.dummy = gpu.types.GPUTexture((1, 1), format="RGBA8", data=gpu.types.Buffer("FLOAT", 4, [1.0] * 4))
        self.dummy_rti = gpu.types.GPUTexture((1, 1), layers=1, format="RGBA32F",
                                              data=gpu.types.Buffer("FLOAT", 4, [0.0] * 4))
        self.no_rti_ubo = gpu.types.GPUUniformBuf(array("f", [0.0]) * gpu_shaders.RTI_FLOATS)
        self.layers = {}  # object key -> _LayerGPU
        self.textures = {}  # image pointer -> GPUTexture
        self.targets = {}  # space pointer -> dict of targets
        self.weights_array = array("f", [0.0]) * gpu_shaders.WEIGHT_FLOATS
        self.weights_ubo = gpu.types.GPUUniformBuf(self.weights_array)
        self.view_ubo = gpu.types.GPUUniformBuf(array("f", [0.0]) * gpu_shaders.VIEW_FLOATS)
        self.stats = {"batch_builds": 0, "texture_uploads": 0, "frames": 0}

    # resources --------------------------------------------------------------

    def mark_dirty(self, key=None, geometry=True, material=True):
        items = self.layers.items() if key is None else [(key, self.layers.get(key))]
        for _k, layer in items:
            if layer is None:
                continue
            layer.geometry_dirty |= geometry
            layer.materials_dirty |= material

    def mark_mesh_dirty(self, mesh_pointer):
        for layer in self.layers.values():
            if layer.mesh_pointer == mesh_pointer:
                layer.geometry_dirty = True

    def drop_textures(self):
        self.textures.clear()
        self.mark_dirty(geometry=False, material=True)

    def _texture(self, image):
        if image is None:
            return None
        key = image.as_pointer()
        tex = self.textures.get(key)
        if tex is not None:
            return tex
        gpu = self.gpu
        try:
            pixels, width, height = materials.image_pixels(image)
        except ValueError:
            return None  # a missing image reads as no map, like an unlinked socket
        if materials.is_srgb(image):
            fmt = "SRGB8_A8"  # texelFetch decodes to linear, exact for 8-bit texels
        elif image.is_float:
            fmt = "RGBA32F"
        else:
            fmt = "RGBA8"
        data = gpu.types.Buffer("FLOAT", len(pixels), pixels)
        tex = gpu.types.GPUTexture((width, height), format=fmt, data=data)
        self.textures[key] = tex
        self.stats["texture_uploads"] += 1
        return tex

    def _material_params(self, obj):
        params = []
        scene = bpy.context.scene
        layer_maps = measure_ops.shaded_materials(obj, scene) if measure_ops.shading_active(scene) else None
        for maps in layer_maps or materials.layer_materials(obj):
            flags = 0
            textures = {}
            for bit, name, sampler in (
                (self.flags.MAP_BASE_COLOR, "base_color", "base_color_tx"),
                (self.flags.MAP_NORMAL, "normal", "normal_tx"),
                (self.flags.MAP_ROUGHNESS, "roughness", "roughness_tx"),
                (self.flags.MAP_METALLIC, "metallic", "metallic_tx"),
                (self.flags.MAP_OCCLUSION, "occlusion", "occlusion_tx"),
            ):
                tex = self._texture(maps[name])
                if tex is not None:
                    flags |= bit
                textures[sampler] = tex if tex is not None else self.dummy
            params.append({
                "flags": flags,
                "textures": textures,
                "base_color_factor": tuple(maps["base_color_factor"]),
                "factors": (float(maps["roughness_factor"]), float(maps["metallic_factor"]),
                            float(maps["normal_strength"]), 0.0),
                "channels": (int(maps["roughness_channel"]), int(maps["metallic_channel"]),
                             int(maps["occlusion_channel"])),
            })
        return params

    def _build_batches(self, obj, depsgraph, layer):
        from . import _strata

        gpu = self.gpu
        mesh = bridge.mesh_arrays(obj, depsgraph, uvs=True, normals=True)  # as the CPU renderer reads it
        if measure_ops.shading_active(bpy.context.scene):
            mesh["loop_uvs"] = measure_ops.shaded_uvs(obj, depsgraph, bpy.context.scene)
        corners = _strata.viewport_corners(mesh)
        draws = []
        for first, count in corners["materials"]:
            if count == 0:
                draws.append(None)
                continue
            lo, hi = first * 3, (first + count) * 3
            vbo = gpu.types.GPUVertBuf(self.vert_format, hi - lo)
            vbo.attr_fill("pos", _shaped(corners["positions"][lo * 3 : hi * 3], 3))
            vbo.attr_fill("nor", _shaped(corners["normals"][lo * 3 : hi * 3], 3))
            vbo.attr_fill("uv", _shaped(corners["uvs"][lo * 2 : hi * 2], 2))
            vbo.attr_fill("tan", _shaped(corners["tangents"][lo * 4 : hi * 4], 4))
            draws.append(gpu.types.GPUBatch(type="TRIS", buf=vbo))
        layer.draws = draws
        layer.mesh_pointer = obj.data.as_pointer()
        layer.has_uvs = corners["has_uvs"]
        layer.triangles = corners["corner_count"] // 3
        layer.geometry_dirty = False
        self.stats["batch_builds"] += 1

    def _rti_texture(self, obj, layer):
        """The layer's RTI coefficient planes as one RGBA32F array texture (None without RTI),
        uploaded once per set of images (a light change re-uploads nothing)."""
        layer.rti_texture = None
        if not rti.has_coefficients(obj):
            return
        key = tuple(p.image.as_pointer() for p in obj.strata_rti.coefficients)
        if layer.rti_ubo is None:
            layer.rti_ubo = self.gpu.types.GPUUniformBuf(array("f", [0.0]) * self.flags.RTI_FLOATS)
        layer.rti_texture = self.textures.get(key)
        if layer.rti_texture is not None:
            return
        try:
            entry = rti.layer_input(obj)
        except rti.RtiError:
            return  # unreadable images: the layer is shaded without its RTI, like a missing map
        data = array("f")
        for plane in entry["planes"]:
            data.extend(plane)
        size = (entry["width"], entry["height"])
        layer.rti_texture = self.gpu.types.GPUTexture(size, layers=len(entry["planes"]), format="RGBA32F",
                                                      data=self.gpu.types.Buffer("FLOAT", len(data), data))
        self.textures[key] = layer.rti_texture
        self.stats["texture_uploads"] += 1

    def layer_gpu(self, obj, depsgraph):
        key = _key(obj)
        layer = self.layers.get(key)
        if layer is None:
            layer = self.layers[key] = _LayerGPU()
        if layer.geometry_dirty:
            self._build_batches(obj, depsgraph, layer)
        if layer.materials_dirty:
            layer.material_params = self._material_params(obj)
            self._rti_texture(obj, layer)
            layer.materials_dirty = False
        if layer.rti_texture is not None:  # the light may change every frame (the drag widget)
            settings = obj.strata_rti
            entry = rti.shading_parameters(obj)
            entry.update(basis=settings.basis, terms=settings.terms, color=settings.color)
            layer.rti_ubo.update(rti_uniforms(entry, rti.coefficient_plane_count(obj)))
        return layer

    def forget_missing(self, keys):
        for key in list(self.layers):
            if key not in keys:
                del self.layers[key]

    def _targets(self, space_key, width, height, k):
        gpu = self.gpu
        t = self.targets.get(space_key)
        if t is not None and t["size"] == (width, height) and t["k"] >= k:
            return t
        k_alloc = max(k, t["k"] if t is not None and t["size"] == (width, height) else 0, 1)
        layer_tx = gpu.types.GPUTexture((width, height), layers=k_alloc, format="RGBA32F")
        depth_tx = gpu.types.GPUTexture((width, height), format="DEPTH_COMPONENT32F")
        composite_tx = gpu.types.GPUTexture((width, height), format="RGBA32F")
        composite_depth_tx = gpu.types.GPUTexture((width, height), format="R32F")
        accum_tx = gpu.types.GPUTexture((width, height), format="RGBA32F")
        t = {
            "size": (width, height),
            "k": k_alloc,
            "layer_tx": layer_tx,
            "depth_tx": depth_tx,
            "layer_fbs": [
                gpu.types.GPUFrameBuffer(depth_slot=depth_tx, color_slots=({"texture": layer_tx, "layer": i},))
                for i in range(k_alloc)
            ],
            "composite_tx": composite_tx,
            "composite_depth_tx": composite_depth_tx,
            "composite_fb": gpu.types.GPUFrameBuffer(color_slots=(composite_tx, composite_depth_tx)),
            "accum_tx": accum_tx,
            "accum_fb": gpu.types.GPUFrameBuffer(color_slots=(accum_tx,)),
        }
        self.targets[space_key] = t
        return t

    # drawing ----------------------------------------------------------------

    def _draw_layer(self, shader, layer, obj, opacity):
        settings = obj.strata
        measured = measure_ops.shading_active(bpy.context.scene)  # the colour map alone: no tint, no RTI
        tint = tuple(settings.tint) + (0.0 if measured else float(settings.tint_strength),)
        for batch, params in zip(layer.draws, layer.material_params + [layer.material_params[-1]] * len(layer.draws)):
            if batch is None:
                continue
            flags = params["flags"] | (self.flags.HAS_UVS if layer.has_uvs else 0)
            shader.uniform_int("map_info", (flags,) + params["channels"])
            shader.uniform_float("base_color_factor", params["base_color_factor"])
            shader.uniform_float("material_factors", params["factors"][:3] + (opacity,))
            shader.uniform_float("tint", tint)
            for sampler, tex in params["textures"].items():
                shader.uniform_sampler(sampler, tex)
            has_rti = layer.rti_texture is not None and not measured
            shader.uniform_block("strata_rti", layer.rti_ubo if has_rti else self.no_rti_ubo)
            shader.uniform_sampler("rti_coefficients_tx", layer.rti_texture if has_rti else self.dummy_rti)
            batch.draw(shader)

    def render(self, context, space_key, objects, width, height):
        """Renders the composite of `objects` for the region's view into the space's composite
        target. Returns the targets (composite_tx holds the image)."""
        gpu = self.gpu
        scene = context.scene
        settings = scene.strata
        region_data = context.region_data
        depsgraph = context.evaluated_depsgraph_get()
        self.forget_missing({_key(o) for o in objects})
        measure_key = measure_ops.view_key(scene)
        if measure_key != getattr(self, "measure_key", None):  # the colours' UVs and maps change
            self.mark_dirty(geometry=True, material=True)
            self.measure_key = measure_key
        gpus = [self.layer_gpu(o, depsgraph) for o in objects]
        k = len(objects)
        weights = layers.weights([o.strata.highlight for o in objects], settings.v_alpha)
        t = self._targets(space_key, width, height, k)

        view_matrix = region_data.view_matrix
        inverse = view_matrix.inverted()
        camera_position = inverse.translation
        camera_back = inverse.col[2].xyz.normalized()
        projection = region_data.window_matrix
        is_perspective = 1 if abs(projection[3][2]) > 1e-12 else 0

        view_projection = projection @ view_matrix
        view = array("f", [view_projection[row][col] for col in range(4) for row in range(4)])  # std140: columns
        view.extend((*camera_position, float(is_perspective), *camera_back,
                     float(SHADING_MODES.get(settings.shading, 2))))
        self.view_ubo.update(view)
        shader = self.shaders["layer"]
        shader.bind()
        shader.uniform_block("strata_view", self.view_ubo)
        gpu.state.face_culling_set("NONE")

        if settings.view_mode == "ALPHA_BLEND":
            with t["accum_fb"].bind():
                t["accum_fb"].clear(color=(0.0, 0.0, 0.0, 0.0))
                gpu.state.depth_test_set("NONE")
                gpu.state.depth_mask_set(False)
                gpu.state.blend_set("ALPHA_PREMULT")
                shader.bind()
                # one opacity for all layers (the panel's Blend Opacity), as the CPU renderer
                opacity = float(settings.blend_opacity)
                for obj, layer in zip(objects, gpus):
                    if opacity > 0.0:
                        self._draw_layer(shader, layer, obj, opacity)
                gpu.state.blend_set("NONE")
            with t["composite_fb"].bind():
                blend = self.shaders["blend"]
                blend.bind()
                blend.uniform_sampler("accum_tx", t["accum_tx"])
                self.fullscreen.draw(blend)
        else:
            gpu.state.blend_set("NONE")
            for i, (obj, layer, w) in enumerate(zip(objects, gpus, weights)):
                fb = t["layer_fbs"][i]
                with fb.bind():
                    fb.clear(color=(0.0, 0.0, 0.0, -1.0), depth=1.0)
                    if w <= 0.0:
                        continue  # weight 0 never contributes: same image, less work
                    gpu.state.depth_test_set("LESS")
                    gpu.state.depth_mask_set(True)
                    shader.bind()
                    self._draw_layer(shader, layer, obj, -1.0)
            gpu.state.depth_test_set("NONE")
            gpu.state.depth_mask_set(False)
            self.weights_array[: len(weights)] = array("f", weights)
            self.weights_ubo.update(self.weights_array)
            with t["composite_fb"].bind():
                resolve = self.shaders["resolve"]
                resolve.bind()
                resolve.uniform_int("layer_count", k)
                resolve.uniform_block("strata_weights", self.weights_ubo)
                resolve.uniform_sampler("layer_color_tx", t["layer_tx"])
                self.fullscreen.draw(resolve)
        self.stats["frames"] += 1
        return t

    def draw_over_viewport(self, t):
        gpu = self.gpu
        gpu.state.blend_set("ALPHA")
        gpu.state.depth_test_set("LESS_EQUAL")
        gpu.state.depth_mask_set(True)
        composite = self.shaders["composite"]
        composite.bind()
        composite.uniform_sampler("composite_tx", t["composite_tx"])
        composite.uniform_sampler("composite_depth_tx", t["composite_depth_tx"])
        self.fullscreen.draw(composite)

    def read_composite(self, space_key):
        """The last composite of a space as a flat list of sRGB straight-alpha floats (RGBA,
        bottom row first) and its size, for tests and benchmarks."""
        t = self.targets.get(space_key)
        if t is None:
            return None, 0, 0
        width, height = t["size"]
        data = t["composite_tx"].read()
        try:
            flat = memoryview(data).cast("B").cast("f")
        except TypeError:  # Blender 3.4's Buffer has no buffer protocol: copy through lists (tests only)
            from itertools import chain

            flat = memoryview(array("f", chain.from_iterable(chain.from_iterable(data.to_list()))))
        return flat, width, height


# --- the CPU renderer's image of the same view (fallback, and the tests' reference)

def _readable_image(image):
    """(pixels, width, height, srgb), or None for an image without pixels: the GPU path reads a
    missing image as no map too."""
    try:
        pixels, width, height = materials.image_pixels(image)
    except ValueError:
        return None
    return pixels, width, height, materials.is_srgb(image)


def native_layers(objects, depsgraph):
    """The layers as ``_strata.render`` takes them, read exactly as the GPU path reads them
    (same meshes, same images and sRGB flags, same factors, same tint rule)."""
    out = []
    scene = bpy.context.scene
    measured = measure_ops.shading_active(scene)
    for obj in objects:
        layer_maps = measure_ops.shaded_materials(obj, scene) if measured else materials.layer_materials(obj)
        mats = [materials.native_material(maps, _readable_image) for maps in layer_maps]
        layer = {
            "mesh": bridge.mesh_arrays(obj, depsgraph, uvs=True, normals=True),
            "materials": mats,
            "highlight": bool(obj.strata.highlight),
            "name": obj.name,
        }
        if obj.strata.tint_strength > 0.0:
            layer["tint"] = tuple(obj.strata.tint)
            layer["tint_strength"] = float(obj.strata.tint_strength)
        try:
            relit = rti.layer_input(obj)
        except rti.RtiError:
            relit = None  # the GPU path shades an unreadable RTI normally too
        if relit is not None:
            layer["rti"] = relit
        if measured:
            measure_ops.apply_shading(layer, obj, depsgraph, scene)
        out.append(layer)
    return out


def native_image(context, objects, width, height):
    """The CPU renderer's image (sRGB straight-alpha float32 RGBA, bottom row first) of the
    region's current view with the scene's settings."""
    from . import _strata

    settings = context.scene.strata
    region_data = context.region_data
    depsgraph = context.evaluated_depsgraph_get()
    result = _strata.render(
        native_layers(objects, depsgraph),
        bridge.matrix_rows(region_data.view_matrix),
        bridge.matrix_rows(region_data.window_matrix),
        width,
        height,
        mode=settings.view_mode,
        shading=measure_ops.native_shading(settings.shading),
        v_alpha=float(settings.v_alpha),
        blend_opacity=float(settings.blend_opacity) if settings.view_mode == "ALPHA_BLEND" else None,
    )
    return result["pixels"]


class _Fallback:
    """The CPU renderer's image over the viewport, while the GPU path is unavailable. Rendered
    again only when the view, the size or the scene changed."""

    def __init__(self):
        self.key = None
        self.texture = None
        self.frames = 0
        self.error = None

    def draw(self, context, objects, width, height):
        import gpu
        from gpu_extras.presets import draw_texture_2d
        from mathutils import Matrix

        settings = context.scene.strata
        key = (
            tuple(v for row in context.region_data.perspective_matrix for v in row),
            width, height, settings.view_mode, settings.shading, round(settings.v_alpha, 6),
            round(settings.blend_opacity, 6), _scene_generation, measure_ops.view_key(context.scene),
            tuple((o.name, o.strata.highlight, tuple(o.strata.tint), o.strata.tint_strength) for o in objects),
            tuple(tuple(rti.shading_parameters(o).values()) for o in objects if rti.has_coefficients(o)),
        )
        if key != self.key:
            pixels = native_image(context, objects, width, height)
            data = gpu.types.Buffer("FLOAT", len(pixels), pixels)
            self.texture = gpu.types.GPUTexture((width, height), format="SRGB8_A8", data=data)
            self.key = key
        gpu.state.blend_set("ALPHA")
        gpu.state.depth_test_set("NONE")
        with gpu.matrix.push_pop(), gpu.matrix.push_pop_projection():
            gpu.matrix.load_identity()
            gpu.matrix.load_projection_matrix(Matrix.Identity(4))
            draw_texture_2d(self.texture, (-1.0, -1.0), 2.0, 2.0)
        self.frames += 1


_fallback = _Fallback()
_scene_generation = 0  # bumped by every depsgraph update: the fallback image is then redone


def fallback():
    return _fallback


def _draw_callback():
    """POST_VIEW draw handler of every 3D View; draws only where the view is on."""
    global _renderer, _error
    context = bpy.context
    space = context.space_data
    if space is None or space.as_pointer() not in _enabled_spaces:
        return
    region = context.region
    if region is None or context.region_data is None or region.width < 1 or region.height < 1:
        return
    started = time.perf_counter()
    gpu = None
    saved = None
    try:
        import gpu

        saved = (
            gpu.state.blend_get(),
            gpu.state.depth_test_get(),
            gpu.state.depth_mask_get(),
            gpu.state.viewport_get(),
        )
        objects = visible_layers(context.scene)
        if not objects:
            _frame_ms[space.as_pointer()] = 0.0
            return
        if _error is None and _renderer is None:
            try:
                _renderer = Renderer()
            except Exception as error:
                _error = _describe(error)
                print(f"Strata layer view: {_error}")
        if _error is not None:
            if _fallback.error is None:
                try:
                    _fallback.draw(context, objects, region.width, region.height)
                except Exception as error:  # the CPU renderer refused the scene: say so, draw nothing
                    _fallback.error = f"{type(error).__name__}: {error}"
                    print(f"Strata layer view fallback: {_fallback.error}")
            _frame_ms[space.as_pointer()] = (time.perf_counter() - started) * 1000.0
            return
        active = gpu.state.active_framebuffer_get()
        t = _renderer.render(context, space.as_pointer(), objects, region.width, region.height)
        gpu.state.viewport_set(*saved[3])
        with active.bind():
            _renderer.draw_over_viewport(t)
            gpu.state.viewport_set(*saved[3])
        # the frame time includes the GPU's work: wait for it by reading one composite pixel
        t["composite_fb"].read_color(0, 0, 1, 1, 4, 0, "FLOAT")
        _frame_ms[space.as_pointer()] = (time.perf_counter() - started) * 1000.0
    except Exception as error:  # never break the viewport: say why once, fall back
        _error = _describe(error)
        print(f"Strata layer view: {_error}")
        _tag_redraw_all()
    finally:
        if gpu is not None and saved is not None:
            gpu.state.blend_set(saved[0])
            gpu.state.depth_test_set(saved[1])
            gpu.state.depth_mask_set(saved[2])
            gpu.state.face_culling_set("NONE")
            gpu.state.viewport_set(*saved[3])


def _describe(error):
    from . import gpu_shaders

    if isinstance(error, gpu_shaders.ShaderError):
        return str(error)
    return f"the GPU layer view failed on this GPU ({type(error).__name__}: {error})"


def _ensure_handler():
    global _handle
    if _handle is None and _enabled_spaces and not bpy.app.background:
        _handle = bpy.types.SpaceView3D.draw_handler_add(_draw_callback, (), "WINDOW", "POST_VIEW")
    elif _handle is not None and not _enabled_spaces:
        bpy.types.SpaceView3D.draw_handler_remove(_handle, "WINDOW")
        _handle = None


def handler_installed():
    return _handle is not None


def _tag_redraw_all():
    wm = bpy.context.window_manager
    if wm is None:
        return
    for window in wm.windows:
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                area.tag_redraw()


def set_enabled(space, enabled, scene=None):
    """Switches the layer view of one 3D View's space on or off."""
    global _error
    key = space.as_pointer()
    if enabled:
        _enabled_spaces.add(key)
        _error = None  # a new try after a failure
        _fallback.error = None
    else:
        _enabled_spaces.discard(key)
        _frame_ms.pop(key, None)
        if _renderer is not None:
            _renderer.targets.pop(key, None)
    _ensure_handler()
    sync_display(scene)
    _tag_redraw_all()


def disable_all(give_back=True):
    """Switches the view off everywhere; ``give_back``: the layers' own drawing returns to the
    3D Views (not when a file is being replaced by another)."""
    global _renderer
    _enabled_spaces.clear()
    _frame_ms.clear()
    _ensure_handler()
    if give_back:
        sync_display()
    _owned.clear()
    _renderer = None  # frees the GPU resources


class STRATA_OT_layer_view_toggle(bpy.types.Operator):
    """Show the artifact's layers in this 3D View: every layer's nearest surface, weighted by highlight and v\u03b1"""

    bl_idname = "strata.layer_view_toggle"
    bl_label = "Layer View"
    bl_options = {"REGISTER"}

    @classmethod
    def poll(cls, context):
        space = context.space_data
        if bpy.app.background or space is None or space.type != "VIEW_3D":
            return poll_failed(cls, NEEDS_3D_VIEW)
        return is_enabled(space) or bool(bridge.layer_objects(context.scene)) or poll_failed(cls, NO_LAYERS)

    def execute(self, context):
        try:
            set_enabled(context.space_data, not is_enabled(context.space_data), context.scene)
        except RuntimeError as error:
            self.report({"ERROR"}, f"Layer view: {error}")
            return {"CANCELLED"}
        return {"FINISHED"}


def draw_panel(layout, context):
    """The layer view's rows of STRATA_PT_view: the toggle, its frame time, any error."""
    space = context.space_data
    if bpy.app.background or space is None or space.type != "VIEW_3D":
        return
    on = is_enabled(space)
    layout.operator("strata.layer_view_toggle", text="Layer View", icon="HIDE_OFF" if on else "HIDE_ON", depress=on)
    if _error is not None and on:
        box = layout.box()
        if _fallback.error is None:
            box.label(text="GPU layer view unavailable: showing the CPU renderer's image", icon="ERROR")
        else:
            box.label(text="Layer view unavailable on this GPU and CPU render failed", icon="ERROR")
        box.label(text=_error[:200])
        if _fallback.error is not None:
            box.label(text=_fallback.error[:200])
    elif on and not visible_layers(context.scene):
        layout.label(text="No visible layers", icon="INFO")
    elif on:
        ms = frame_time_ms(space)
        layout.label(text=f"Frame time: {ms:.1f} ms" if ms is not None else "Frame time: -", icon="TIME")


# --- handlers: depsgraph changes, undo, file load


@persistent
def _on_depsgraph_update(scene, depsgraph):
    global _scene_generation
    _scene_generation += 1
    if _renderer is not None:
        for update in depsgraph.updates:
            data = update.id
            if isinstance(data, bpy.types.Object):
                if update.is_updated_geometry or update.is_updated_transform:
                    _renderer.mark_dirty(_key(data.original), geometry=True, material=True)
            elif isinstance(data, bpy.types.Mesh):
                _renderer.mark_mesh_dirty(data.original.as_pointer())
            elif isinstance(data, (bpy.types.Material, bpy.types.NodeTree)):
                _renderer.mark_dirty(geometry=False, material=True)
            elif isinstance(data, bpy.types.Image):
                _renderer.drop_textures()
    if _enabled_spaces:
        sync_display(scene)


@persistent
def _on_undo(scene, *_args):
    if _renderer is not None:
        _renderer.mark_dirty()
        _renderer.drop_textures()
    if _enabled_spaces:
        sync_display(scene)


@persistent
def _on_load_pre(*_args):
    disable_all(give_back=False)


@persistent
def _on_save_pre(*_args):
    # the file is written with every 3D View out of the layer view's local view: opened in a
    # Blender without Strata it shows every object; save_post takes the layers out again (until
    # then no update may sync the views back into local view)
    global _syncing
    view_layer = bpy.context.view_layer
    _syncing = True
    for key in list(_owned):
        _show_layers_in(key, view_layer)


@persistent
def _on_save_post(*_args):
    global _syncing
    _syncing = False
    if _enabled_spaces:
        sync_display()


@persistent
def _on_load_post(*_args):
    # the view is off after loading: a file saved while it was on gets its objects back
    restore_all()


_HANDLERS = (
    ("depsgraph_update_post", _on_depsgraph_update),
    ("undo_post", _on_undo),
    ("redo_post", _on_undo),
    ("load_pre", _on_load_pre),
    ("load_post", _on_load_post),
    ("save_pre", _on_save_pre),
    ("save_post", _on_save_post),
    ("save_post_fail", _on_save_post),  # Blender 4.2+; a failed save gives the views back too
)

classes = (STRATA_OT_layer_view_toggle,)


_register_classes, _unregister_classes = class_registration(classes)


def register():
    _register_classes()
    for name, function in _HANDLERS:
        if hasattr(bpy.app.handlers, name):
            getattr(bpy.app.handlers, name).append(function)


def unregister():
    for name, function in _HANDLERS:
        handlers = getattr(bpy.app.handlers, name, ())
        if function in handlers:
            handlers.remove(function)
    try:
        disable_all()
    except (AttributeError, RuntimeError):  # restricted context (e.g. quitting): nothing to give back
        disable_all(give_back=False)
    _unregister_classes()

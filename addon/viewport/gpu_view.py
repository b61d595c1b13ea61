# SPDX-License-Identifier: GPL-3.0-or-later
"""The layer view's GPU side: per-layer batches and textures, the targets per 3D View, and the
passes (ARCHITECTURE.md §4), drawn with the ``gpu`` module and the shaders in ``shaders/``.

Per redraw, in every 3D View that has the view on:
  1. geometry pass: each layer with an ordinary depth test into its own slice of an array
     texture (shaded colour, facing, depth), one draw per material;
  2. resolve pass: the selection rule and the weights, one full-screen triangle, into the
     composite target (sRGB, straight alpha: the CPU renderer's kind of pixel);
  3. the composite over the viewport, depth tested against the rest of the scene.
The comparison mode draws the same layers with plain alpha blending instead of 1 and 2.

Resources (shaders, batches, textures, targets) are made on first draw, kept between
redraws, resized with the region, and rebuilt only for layers whose evaluated mesh or
material changed (depsgraph updates): orbiting re-uploads nothing. Python work per frame is
per layer and per material, never per triangle. Nothing here touches ``gpu`` in background
mode: ``gpu`` is imported when the first Renderer is made.
"""

from array import array

import bpy

from .. import bridge, gather, measure_ops, rti, section
from ..pure import layers, materials

SHADING_MODES = {"GEOMETRY": 0, "NORMAL": 1, "PBR": 2}
VERTEX_BYTES = 48  # the layer pass's vertex: pos, nor (3 floats each), uv (2), tan (4)


object_key = gather.object_key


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
        self.vertices = 0
        self.tangents = False  # the vertex buffer has a normal map's tangents
        self.mesh_pointer = 0
        self.fingerprint = None  # geometry_fingerprint of what the batches were built from
        self.verify_geometry = False  # tagged by Blender: rebuild only if the fingerprint changed
        self.rti_texture = None  # the RTI's coefficient planes (array texture), None without RTI
        self.rti_ubo = None
        self.notes = []  # what the gatherer left out of this layer (an unreadable map or RTI), for the panel


def shaped_by_mesh_alone(obj):
    """True for a mesh object whose mesh and matrix alone shape its layer (no modifiers, shape keys
    or custom normals): the one kind geometry_fingerprint describes."""
    if obj.type != "MESH" or obj.modifiers:
        return False
    return obj.data.shape_keys is None and not obj.data.has_custom_normals


def geometry_fingerprint(obj, depsgraph, sources=None):
    """What a layer's batches are built from, in one number, for an object shaped_by_mesh_alone
    (None for any other): the mesh, and bridge.mesh_fingerprint of every array the gatherer reads
    from it (positions, corners, faces, materials, normals or smoothing, UVs) and its matrix.
    Reading it costs about 45 ms for 250,000 triangles in Blender 3.4, where rebuilding the
    layer's batches and drawing them anew costs 300-500 ms. ``sources``: the arrays a build has
    just read (bridge.mesh_reading's), summed up instead of read again."""
    if not shaped_by_mesh_alone(obj):
        return None
    crc = bridge.fingerprint_of(sources) if sources else bridge.mesh_fingerprint(obj, depsgraph)
    return (obj.data.as_pointer(), crc)


_RTI_MODES = {"STANDARD": 0, "SPECULAR": 1, "DIFFUSE_GAIN": 2, "NORMALS": 3}
_RTI_COLORS = {"RGB": 0, "LRGB": 1, "LUM": 2}


def rti_uniforms(entry, planes):
    """The StrataRti uniform block (shaders.RTI_STRUCT) of a layer's RTI: ``entry`` is
    rti.shading_parameters() plus 'basis', 'terms', 'color'; the weights come from the native
    code, so the GPU and the CPU renderer use the same numbers."""
    from .. import _strata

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

        from . import shaders

        self.gpu = gpu
        self.shaders = shaders.create_shaders()
        self.flags = shaders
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
        self.no_rti_ubo = gpu.types.GPUUniformBuf(array("f", [0.0]) * shaders.RTI_FLOATS)
        self.layers = {}  # object key -> _LayerGPU
        self.textures = {}  # image pointer -> GPUTexture
        self.texture_bytes = {}  # the same keys -> the bytes its texture holds on the GPU
        self.targets = {}  # space pointer -> dict of targets
        self.weights_array = array("f", [0.0]) * shaders.WEIGHT_FLOATS
        self.weights_ubo = gpu.types.GPUUniformBuf(self.weights_array)
        self.view_ubo = gpu.types.GPUUniformBuf(array("f", [0.0]) * shaders.VIEW_FLOATS)
        self.section_error = None  # why the view is drawn uncut although Section View is on
        self.section_array = array("f", [0.0]) * shaders.SECTION_FLOATS
        self.section_ubo = gpu.types.GPUUniformBuf(self.section_array)
        # texture_uploads counts every texture made, textures_from_blender those Blender had made
        self.stats = {"batch_builds": 0, "texture_uploads": 0, "textures_from_blender": 0, "frames": 0}

    # resources --------------------------------------------------------------

    def mark_dirty(self, key=None, geometry=True, material=True):
        items = self.layers.items() if key is None else [(key, self.layers.get(key))]
        for _k, layer in items:
            if layer is None:
                continue
            layer.geometry_dirty |= geometry
            layer.materials_dirty |= material

    def object_updated(self, obj):
        """A depsgraph update tagged the layer object's geometry or transform. Blender tags both
        (and the object's mesh) whenever a property of the object's own changes, such as its
        highlight or tint, which the view draws from uniforms: so a layer whose mesh alone shapes
        it is only checked (geometry_fingerprint) before its next draw, and rebuilt if it changed;
        any other is rebuilt. Its materials are read again."""
        layer = self.layers.get(object_key(obj))
        if layer is None:
            return
        if layer.fingerprint is not None and shaped_by_mesh_alone(obj):
            layer.verify_geometry = True
            layer.materials_dirty = True
        else:
            self.mark_dirty(object_key(obj), geometry=True, material=True)

    def mark_mesh_dirty(self, mesh_pointer):
        for layer in self.layers.values():
            if layer.mesh_pointer == mesh_pointer:
                if layer.fingerprint is not None:
                    layer.verify_geometry = True  # (see object_updated)
                else:
                    layer.geometry_dirty = True

    def drop_textures(self):
        self.textures.clear()
        self.texture_bytes.clear()
        self.mark_dirty(geometry=False, material=True)

    def _texture(self, gatherer, obj, image):
        if image is None:
            return None
        key = image.as_pointer()
        tex = self.textures.get(key)
        if tex is not None:
            return tex
        tex = self._blenders_texture(image)
        if tex is not None:
            self.stats["textures_from_blender"] += 1
            fmt, width, height = tex.format, tex.width, tex.height
        else:
            gpu = self.gpu
            read = gatherer.image_pixels(obj, image)
            if read is None:
                return None  # unreadable: the layer is drawn without that map, and the panel says so
            pixels, width, height = read
            if materials.is_srgb(image):
                fmt = "SRGB8_A8"  # texelFetch decodes to linear, exact for 8-bit texels
            elif image.is_float:
                fmt = "RGBA32F"
            else:
                fmt = "RGBA8"
            data = gpu.types.Buffer("FLOAT", len(pixels), pixels)
            tex = gpu.types.GPUTexture((width, height), format=fmt, data=data)
        self.textures[key] = tex
        self.texture_bytes[key] = width * height * (16 if fmt == "RGBA32F" else 4)
        self.stats["texture_uploads"] += 1
        return tex

    def _blenders_texture(self, image):
        """Blender's own GPU texture of an 8-bit image (gpu.texture.from_image: made from the bytes
        Blender holds, with no float copy of the pixels: 256 MB and about half a second for a 4096²
        image), where it is exactly the texture the view would make from Image.pixels: the bytes
        are the file's (materials.byte_exact_file), Blender stores them unchanged (SRGB8_A8 for an
        sRGB image, RGBA8 for a data image) and at full size; else None."""
        expected = {"sRGB": "SRGB8_A8", "Non-Color": "RGBA8", "Raw": "RGBA8"}.get(image.colorspace_settings.name)
        if expected is None or materials.byte_exact_file(image) is None:
            return None
        try:
            tex = self.gpu.texture.from_image(image)
        except Exception:  # Blender could not make it (its own message is in its log): the view makes its own
            return None
        if tex.format != expected or (tex.width, tex.height) != tuple(image.size):
            return None  # converted or scaled by Blender (a texture size limit, say)
        return tex

    def _material_params(self, gatherer, obj):
        params = []
        for maps in gatherer.material_maps(obj):
            flags = 0
            textures = {}
            for bit, name, sampler in (
                (self.flags.MAP_BASE_COLOR, "base_color", "base_color_tx"),
                (self.flags.MAP_NORMAL, "normal", "normal_tx"),
                (self.flags.MAP_ROUGHNESS, "roughness", "roughness_tx"),
                (self.flags.MAP_METALLIC, "metallic", "metallic_tx"),
                (self.flags.MAP_OCCLUSION, "occlusion", "occlusion_tx"),
            ):
                tex = self._texture(gatherer, obj, maps[name])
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

    def _build_batches(self, gatherer, obj, depsgraph, layer, tangents):
        """The layer's vertex buffer (corners with equal attributes share a vertex:
        _strata.viewport_mesh) and one indexed batch per material over it; ``tangents`` only for a
        layer with a normal map (the UVs' flat tangents split every vertex of the triangles)."""
        from .. import _strata

        gpu = self.gpu
        sources = []
        mesh = gatherer.mesh(obj, sources=sources)  # as the CPU renderer reads it
        fingerprint = geometry_fingerprint(obj, depsgraph, sources)
        if measure_ops.shading_active(bpy.context.scene):
            mesh["loop_uvs"] = measure_ops.shaded_uvs(obj, depsgraph, bpy.context.scene)
        built = _strata.viewport_mesh(mesh, tangents=tangents)
        del mesh
        draws = []
        vbo = None
        if built["vertex_count"]:
            vbo = gpu.types.GPUVertBuf(self.vert_format, built["vertex_count"])
            vbo.attr_fill("pos", _shaped(built["positions"], 3))
            vbo.attr_fill("nor", _shaped(built["normals"], 3))
            vbo.attr_fill("uv", _shaped(built["uvs"], 2))
            vbo.attr_fill("tan", _shaped(built["tangents"], 4))
        indices = memoryview(built["indices"]).cast("B")
        for first, count in built["materials"]:
            if count == 0:
                draws.append(None)
                continue
            triangles = indices[first * 12 : (first + count) * 12].cast("I", (count, 3))
            ibo = gpu.types.GPUIndexBuf(type="TRIS", seq=triangles)
            draws.append(gpu.types.GPUBatch(type="TRIS", buf=vbo, elem=ibo))
        layer.draws = draws
        layer.mesh_pointer = obj.data.as_pointer()
        layer.fingerprint = fingerprint
        layer.verify_geometry = False
        layer.has_uvs = built["has_uvs"]
        layer.tangents = tangents
        layer.triangles = len(built["indices"]) // 3
        layer.vertices = built["vertex_count"]
        layer.geometry_dirty = False
        self.stats["batch_builds"] += 1

    def _rti_texture(self, gatherer, obj, layer):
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
        entry = gatherer.rti(obj)
        if entry is None:
            return  # unreadable images (or the Measure shading): the layer is shaded without its RTI
        data = array("f")
        for plane in entry["planes"]:
            data.extend(plane)
        size = (entry["width"], entry["height"])
        layer.rti_texture = self.gpu.types.GPUTexture(size, layers=len(entry["planes"]), format="RGBA32F",
                                                      data=self.gpu.types.Buffer("FLOAT", len(data), data))
        self.textures[key] = layer.rti_texture
        self.texture_bytes[key] = size[0] * size[1] * len(entry["planes"]) * 16
        self.stats["texture_uploads"] += 1

    def layer_gpu(self, obj, depsgraph):
        key = object_key(obj)
        layer = self.layers.get(key)
        if layer is None:
            layer = self.layers[key] = _LayerGPU()
        # the live view's rule; float pixels, what GPU textures are made from
        gatherer = gather.Gatherer(bpy.context.scene, depsgraph, lenient=True, float_pixels=True)
        if layer.verify_geometry and not layer.geometry_dirty:
            layer.geometry_dirty = geometry_fingerprint(obj, depsgraph) != layer.fingerprint
            layer.verify_geometry = False
        if layer.geometry_dirty or layer.materials_dirty:
            # tangents for a normal map only: a material change that adds or removes one rebuilds
            tangents = any(maps["normal"] is not None for maps in gatherer.material_maps(obj))
            layer.geometry_dirty |= tangents != layer.tangents
        if layer.geometry_dirty:
            self._build_batches(gatherer, obj, depsgraph, layer, tangents)
        if layer.materials_dirty:
            layer.material_params = self._material_params(gatherer, obj)
            self._rti_texture(gatherer, obj, layer)
            layer.notes = gatherer.notes
            layer.materials_dirty = False
        if layer.rti_texture is not None:  # the light may change every frame (the drag widget)
            settings = obj.strata_rti
            entry = rti.shading_parameters(obj)
            entry.update(basis=settings.basis, terms=settings.terms, color=settings.color)
            layer.rti_ubo.update(rti_uniforms(entry, rti.coefficient_plane_count(obj)))
        return layer

    def gpu_memory(self):
        """Bytes the view holds on the GPU for the layers it drew last, by kind: 'geometry' (vertex
        buffers, VERTEX_BYTES per vertex, and index buffers, 4 bytes per corner as uploaded),
        'textures' (their maps and RTI planes) and 'targets' (every 3D View's passes); for the
        benchmarks and the tests."""
        geometry = sum(layer.vertices * VERTEX_BYTES + layer.triangles * 12 for layer in self.layers.values())
        used = {id(layer.rti_texture) for layer in self.layers.values() if layer.rti_texture is not None}
        used.update(id(tex) for layer in self.layers.values() for params in layer.material_params
                    for tex in params["textures"].values())
        textures = sum(self.texture_bytes[key] for key, tex in self.textures.items() if id(tex) in used)
        targets = 0
        for t in self.targets.values():
            width, height = t["size"]
            targets += width * height * (16 * t["k"] + 4 + 16 + 4 + 16)  # slices, depth, composite + depth, accum
        return {"geometry": geometry, "textures": textures, "targets": targets}

    def notes(self):
        """What the gatherer left out of the layers drawn (unreadable maps, RTI), for the panel."""
        return [note for layer in self.layers.values() for note in layer.notes]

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

    def _section(self, context, view_projection, objects, gpus):
        """The section plane for the view's uniforms (all 0: none), read on every frame, so the
        empty's move or turn redraws the cut; the caps' uniforms (the view rays, each layer's cap
        colour: its tint, or in Measure shading its first material's base colour, as the CPU renderer's)."""
        try:
            plane = section.view_plane(context)
            self.section_error = None
        except section.SectionError as error:  # a zero-scale empty: drawn uncut, the panel says why
            plane, self.section_error = None, str(error)
        if plane is None:
            return (0.0, 0.0, 0.0, 0.0)
        length = sum(v * v for v in plane[:3]) ** 0.5
        rays = view_projection.inverted()
        data = self.section_array
        data[:16] = array("f", [rays[row][col] for col in range(4) for row in range(4)])  # std140: columns
        measured = measure_ops.shading_active(context.scene)
        for i, (obj, layer) in enumerate(zip(objects, gpus)):
            if not measured:  # the tint whatever its strength, as the CPU renderer's caps
                tint = tuple(obj.strata.tint)
            elif layer.material_params:
                tint = layer.material_params[0]["base_color_factor"][:3]
            else:
                tint = (0.8, 0.8, 0.8)
            data[16 + 4 * i : 20 + 4 * i] = array("f", (*tint, 1.0))
        self.section_ubo.update(data)
        return tuple(v / length for v in plane)

    def render(self, context, space_key, objects, width, height):
        """Renders the composite of `objects` for the region's view into the space's composite
        target. Returns the targets (composite_tx holds the image)."""
        gpu = self.gpu
        scene = context.scene
        settings = scene.strata
        region_data = context.region_data
        depsgraph = context.evaluated_depsgraph_get()
        self.forget_missing({object_key(o) for o in objects})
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
        view.extend(self._section(context, view_projection, objects, gpus))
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
                resolve.uniform_block("strata_view", self.view_ubo)
                resolve.uniform_block("strata_section", self.section_ubo)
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

# SPDX-License-Identifier: GPL-3.0-or-later
"""The layer view's GPU shaders, built with ``gpu.shader.create_from_info`` from the GLSL files
staged in the add-on's ``shaders/`` folder (``shaders/strata_*.glsl``).

One code base for Blender 3.4 through 5.x: no ``bgl``, no direct ``GPUShader(...)``, push
constants only read in the shaders. The shared library (strata_shading_lib.glsl) is pasted in
front of each stage that needs it (the gpu module has no ``#include``). Nothing here runs in
background mode: the caller checks first, and ``gpu`` is imported only inside the functions.
"""

import os

# the add-on's shaders/ folder, beside this package
SHADER_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "shaders")
MAX_LAYERS = 64  # = layers.MAX_LAYERS: one weight per layer in the resolve pass

# bits of the layer pass's map_flags push constant (strata_layer_frag.glsl)
MAP_BASE_COLOR, MAP_NORMAL, MAP_ROUGHNESS, MAP_METALLIC, MAP_OCCLUSION = 1, 2, 4, 8, 16
HAS_UVS = 256


# per-frame constants in uniform buffers (std140; all floats so Python packs them with array('f')):
# push constants stay below the 128 bytes every backend guarantees
VIEW_STRUCT = """
struct StrataView {
  mat4 view_projection;  /* window_matrix x view_matrix of the region */
  vec4 camera_position;  /* xyz world position, w = 1 for a perspective view, 0 orthographic */
  vec4 camera_back;      /* xyz unit vector towards an orthographic viewer, w = shading mode */
  vec4 section_plane;    /* unit normal xyz, offset w: n.x + w > 0 is sawn off; all 0: no section */
};
"""
VIEW_FLOATS = 28
# the section's caps in the resolve pass (strata_resolve_frag.glsl)
SECTION_STRUCT = """
struct StrataSection {
  mat4 world_from_clip;  /* the inverse of view_projection: the pixels' view rays */
  vec4 cap_tint[%d];     /* rgb: the colour layer i's cap is lit with (linear) */
};
""" % MAX_LAYERS
SECTION_FLOATS = 16 + 4 * MAX_LAYERS
WEIGHTS_STRUCT = """
struct StrataWeights {
  vec4 weights[%d]; /* the Rule's weight of layer i is weights[i / 4][i %% 4] */
};
""" % (MAX_LAYERS // 4)
WEIGHT_FLOATS = MAX_LAYERS
# a layer's RTI (strata_rti_lib.glsl, strata_rti_layer_color): the light's basis weights and the
# mode, per layer; info.w = 0 for a layer without RTI
RTI_STRUCT = """
struct StrataRti {
  vec4 weights[3];  /* rti_weights of the light (9 used) */
  vec4 light;       /* xyz light in the RTI frame, w = mode (0 default, 1 specular, 2 gain, 3 normals) */
  vec4 params;      /* kd, ks, exponent, gain */
  vec4 info;        /* 1 for HSH, terms, colour (0 RGB, 1 LRGB, 2 LUM), coefficient planes */
};
"""
RTI_FLOATS = 24


class ShaderError(RuntimeError):
    """A Strata shader failed to load or compile; the message says which and why."""


def read_source(name):
    path = os.path.join(SHADER_DIR, name)
    try:
        with open(path, encoding="utf-8") as handle:
            return handle.read()
    except OSError as error:
        raise ShaderError(f"shader file {name} is missing from the add-on ({error.strerror})") from None


def _fullscreen_info(gpu, name):
    """A create info with the fullscreen triangle's vertex stage (pos -> screen_uv)."""
    info = gpu.types.GPUShaderCreateInfo()
    iface = gpu.types.GPUStageInterfaceInfo(f"strata_{name}_iface")
    iface.smooth("VEC2", "screen_uv")
    info.vertex_in(0, "VEC2", "pos")
    info.vertex_out(iface)
    info.vertex_source(read_source("strata_fullscreen_vert.glsl"))
    return info, iface


def _compile(gpu, info, name):
    try:
        return gpu.shader.create_from_info(info)
    except Exception as error:  # Blender raises a plain Exception with the compiler log
        raise ShaderError(f"the {name} shader did not compile on this GPU: {error}") from None


def create_shaders():
    """Compiles every shader of the layer view. Returns a dict by role (layer, resolve, blend,
    composite); the stage-interface objects are kept too, since the create infos refer to them.
    Raises ShaderError with a clear message."""
    import gpu

    lib = read_source("strata_shading_lib.glsl")
    shaders = {}
    keep = []

    def finish(name, info, iface, *fragment_files):
        """The fragment stage (the shading library first), compiled as shaders[name]."""
        info.fragment_source(lib + "".join(read_source(f) for f in fragment_files))
        shaders[name] = _compile(gpu, info, name)
        keep.extend((info, iface))  # the shader refers to both: they must outlive it

    # geometry pass: one layer into its slice (or, with opacity >= 0, into the blend target)
    info = gpu.types.GPUShaderCreateInfo()
    iface = gpu.types.GPUStageInterfaceInfo("strata_layer_iface")
    iface.smooth("VEC3", "world_position")
    iface.smooth("VEC3", "world_normal")
    iface.smooth("VEC2", "corner_uv")
    iface.smooth("VEC4", "world_tangent")
    info.vertex_in(0, "VEC3", "pos")
    info.vertex_in(1, "VEC3", "nor")
    info.vertex_in(2, "VEC2", "uv")
    info.vertex_in(3, "VEC4", "tan")
    info.vertex_out(iface)
    info.typedef_source(VIEW_STRUCT + RTI_STRUCT)
    info.uniform_buf(0, "StrataView", "strata_view")
    info.uniform_buf(1, "StrataRti", "strata_rti")
    info.push_constant("VEC4", "base_color_factor")
    info.push_constant("VEC4", "material_factors")  # roughness, metallic, normal strength, opacity
    info.push_constant("VEC4", "tint")  # linear rgb, strength (0: no tint)
    info.push_constant("IVEC4", "map_info")  # map flags, roughness / metallic / occlusion channel
    for slot, sampler in enumerate(("base_color_tx", "normal_tx", "roughness_tx", "metallic_tx", "occlusion_tx")):
        info.sampler(slot, "FLOAT_2D", sampler)
    info.sampler(5, "FLOAT_2D_ARRAY", "rti_coefficients_tx")
    info.fragment_out(0, "VEC4", "out_color")
    info.vertex_source(read_source("strata_layer_vert.glsl"))
    finish("layer", info, iface, "strata_rti_lib.glsl", "strata_layer_frag.glsl")

    info, iface = _fullscreen_info(gpu, "resolve")
    info.typedef_source(WEIGHTS_STRUCT + VIEW_STRUCT + SECTION_STRUCT)
    info.uniform_buf(0, "StrataWeights", "strata_weights")
    info.uniform_buf(1, "StrataView", "strata_view")
    info.uniform_buf(2, "StrataSection", "strata_section")
    info.push_constant("INT", "layer_count")
    info.sampler(0, "FLOAT_2D_ARRAY", "layer_color_tx")
    info.fragment_out(0, "VEC4", "out_color")
    info.fragment_out(1, "FLOAT", "out_depth")
    finish("resolve", info, iface, "strata_resolve_frag.glsl")

    info, iface = _fullscreen_info(gpu, "blend")
    info.sampler(0, "FLOAT_2D", "accum_tx")
    info.fragment_out(0, "VEC4", "out_color")
    info.fragment_out(1, "FLOAT", "out_depth")
    finish("blend", info, iface, "strata_blend_frag.glsl")

    info, iface = _fullscreen_info(gpu, "composite")
    info.sampler(0, "FLOAT_2D", "composite_tx")
    info.sampler(1, "FLOAT_2D", "composite_depth_tx")
    info.fragment_out(0, "VEC4", "out_color")
    finish("composite", info, iface, "strata_composite_frag.glsl")

    shaders["_keep"] = keep
    return shaders

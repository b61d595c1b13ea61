# SPDX-License-Identifier: GPL-3.0-or-later
"""The CPU renderer's image of a 3D View's layer view: the fallback drawn while the GPU path is
unavailable, and the reference the GPU-equals-CPU tests compare with."""

from .. import bridge, gather, measure_ops, rti, section


def native_image(context, objects, width, height, notes=None):
    """The CPU renderer's image (sRGB straight-alpha float32 RGBA, bottom row first) of the
    region's current view with the scene's settings, from the layers as the GPU path reads them
    (gather.py, the live view's rule: what cannot be read is left out and appended to ``notes``)."""
    from .. import _strata

    settings = context.scene.strata
    region_data = context.region_data
    depsgraph = context.evaluated_depsgraph_get()
    layers, left_out = gather.render_layers(context.scene, depsgraph, objects, lenient=True)
    if notes is not None:
        notes.extend(left_out)
    result = _strata.render(
        layers,
        bridge.matrix_rows(region_data.view_matrix),
        bridge.matrix_rows(region_data.window_matrix),
        width,
        height,
        mode=settings.view_mode,
        shading=measure_ops.native_shading(settings.shading),
        v_alpha=float(settings.v_alpha),
        blend_opacity=float(settings.blend_opacity) if settings.view_mode == "ALPHA_BLEND" else None,
        section=section.view_plane(context),
    )
    return result["pixels"]


class Fallback:
    """The CPU renderer's image over the viewport, while the GPU path is unavailable. Rendered
    again only when the view, the size or the scene changed."""

    def __init__(self):
        self.key = None
        self.texture = None
        self.frames = 0
        self.error = None
        self.notes = []  # what the last image left out (gather.py's live-view rule), for the panel

    def draw(self, context, objects, width, height, generation):
        """``generation``: the count of depsgraph updates so far; the image is redone when it changes."""
        import gpu
        from gpu_extras.presets import draw_texture_2d
        from mathutils import Matrix

        settings = context.scene.strata
        key = (
            tuple(v for row in context.region_data.perspective_matrix for v in row),
            width, height, settings.view_mode, settings.shading, round(settings.v_alpha, 6),
            round(settings.blend_opacity, 6), generation, measure_ops.view_key(context.scene),
            tuple((o.name, o.strata.highlight, tuple(o.strata.tint), o.strata.tint_strength) for o in objects),
            tuple(tuple(rti.shading_parameters(o).values()) for o in objects if rti.has_coefficients(o)),
            section.view_plane(context),
        )
        if key != self.key:
            notes = []
            pixels = native_image(context, objects, width, height, notes)
            self.notes = notes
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

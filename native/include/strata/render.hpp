// Strata core: the multi-layer renderer (the paper's §3.2), exact and CPU-only.
//
// Input: the layers' world-space meshes (MeshView, as the add-on reads them), their materials
// (ImageView maps + factors from each material's Principled BSDF), a camera (view + projection
// matrices) and the view settings. Output: RGBA, sRGB encoded, straight alpha, rows bottom
// first like Blender's Image.pixels; uncovered pixels are (0, 0, 0, 0).
//
// Conventions
//   matrices  16 floats, row-major as mathutils.Matrix rows ([v for row in m for v in row]);
//             view maps world -> eye space, projection eye -> clip with OpenGL conventions
//             (NDC z in [-1, 1]). Blender camera: projection = calc_matrix_camera(...),
//             view = matrix_world.inverted(); 3D View: region_3d.view_matrix / window_matrix.
//   facing    counter-clockwise in window coordinates (x right, y up) is front facing, which is
//             Blender's outward orientation seen from outside.
//   coverage  a pixel is covered by a triangle when its centre is inside (top-left fill rule on
//             8-bit sub-pixel fixed point, so shared edges are covered exactly once).
//   clipping  triangles are clipped to the view frustum in clip space (near plane included):
//             nothing behind the camera is drawn and nothing wraps around.
//
// Selection and weights follow ARCHITECTURE.md §4 (Rule selection, Rule weights): for each
// layer only its nearest fragment counts (front facing: present; back facing or none: absent);
// present layers are averaged with the d / v_alpha weights, renormalized to sum to 1.
// k is the number of layers passed (an empty layer counts in k but is never present).
//
// Two paths give the same selection on every pixel (tests prove it):
//   per_layer  one depth-tested pass per layer into per-layer nearest-fragment tiles (fast)
//   abuffer    all fragments of all layers per pixel (count pass, prefix sum, fill, per-pixel
//              sort by depth): the paper's literal method, the reference
// Both share one resolve and one shading model (strata/shading.hpp), deferred: at most one
// fragment per layer per pixel is shaded. Work is split over screen tiles on the core's workers;
// the output does not depend on the thread count.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "strata/image.hpp"
#include "strata/limits.hpp"
#include "strata/mesh.hpp"
#include "strata/progress.hpp"
#include "strata/rti.hpp"
#include "strata/status.hpp"

namespace strata {

// a material as read from a Principled BSDF: each map may be empty (then its factor alone is
// used); maps are multiplied by their factor. Channels: roughness / metallic / occlusion read one
// channel of their image (0 = R, 1 = G, 2 = B), so a glTF ORM image works with channels 1, 2, 0.
struct MaterialView {
  ImageView base_color;  // sRGB by default (decoded to linear); alpha ignored (layers are opaque)
  float base_color_factor[4] = {0.8f, 0.8f, 0.8f, 1.0f};  // linear, Principled "Base Color"
  ImageView normal{nullptr, 0, 0, false};  // tangent-space normal map, Blender/OpenGL convention (green = +V)
  float normal_strength = 1.0f;
  ImageView roughness{nullptr, 0, 0, false};  // data maps are linear unless srgb is set
  float roughness_factor = 0.5f;
  int roughness_channel = 0;
  ImageView metallic{nullptr, 0, 0, false};
  float metallic_factor = 0.0f;
  int metallic_channel = 0;
  ImageView occlusion{nullptr, 0, 0, false};
  int occlusion_channel = 0;
};

// an RTI relit on a layer: its coefficient maps in the layer's UV space (rti_bake with
// coefficients = true; layout at rti_texel_floats in strata/rti.hpp) and the light. Fragments
// sample them bilinearly at their uv (clamped to the edge: an RTI does not tile) and take the relit
// colour instead of the PBR one (native/src/render/rti_shade.cpp). The light is in the RTI's frame (UV
// mapping: the layer object's axes; projection: the RTI camera's), the viewer at +z of it, so a
// relit layer looks as the RTI viewer shows the RTI, from every view.
struct RtiView {
  const float* planes[max_rti_planes] = {};  // plane_count RGBA planes, width * height each, bottom row first
  int plane_count = 0;                       // 0: no RTI on the layer
  int width = 0, height = 0;
  // basis, colour kind, terms, mode parameters and the light (setup.params.light); fill with
  // rti_relight_setup(basis, color, terms, params) so the weights are computed once per render
  RtiRelightSetup setup;
  bool empty() const { return plane_count == 0; }
};

struct LayerView {
  MeshView mesh;                        // world space; tri_materials index `materials`
  std::vector<MaterialView> materials;  // may be empty: a default grey material
  bool highlight = false;
  bool has_tint = false;
  float tint[3] = {1, 1, 1};  // linear rgb
  float tint_strength = 1.0f;  // 0: shaded colour, 1: tint x lighting
  std::string name;            // for messages
  RtiView rti;                 // empty unless the layer shows an RTI
};

enum class ViewMode { layers, alpha_blend };
enum class ShadingMode { geometry, normal_map, pbr };
enum class RenderPath { per_layer, abuffer };

struct RenderSettings {
  float view[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  float projection[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  int width = 0, height = 0;
  ViewMode mode = ViewMode::layers;
  ShadingMode shading = ShadingMode::pbr;
  float v_alpha = 0.5f;  // 0..1
  float blend_opacity = -1.0f;  // alpha_blend: opacity of every fragment; < 0: the layer's weight
  RenderPath path = RenderPath::per_layer;
  bool diagnostics = false;  // fill the diagnostic maps of RenderResult
  int threads = 0;           // 0: one per hardware thread
  // the section (docs/section.md): when set, the world-space plane a x + b y + c z + d = 0 cuts
  // the layers and its side a x + b y + c z + d > 0 is removed (sawn off). Every path draws only
  // what is left (triangles are clipped against the plane as against the frustum), and where a
  // layer's nearest remaining fragment faces away the pixel shows the cap (the layer contains
  // the point where the view ray meets the plane): see RenderResult's rule in docs/renderer.md.
  // (a, b, c) need not be unit length but must not be zero.
  bool has_section = false;
  float section[4] = {0, 0, 1, 0};
};


struct RenderResult {
  int width = 0, height = 0;
  std::vector<float> rgba;  // width * height * 4, sRGB, straight alpha, bottom row first
  // diagnostics (only with RenderSettings::diagnostics), each bottom row first:
  std::vector<uint32_t> fragment_count;  // fragments of all layers at each pixel (both facings)
  std::vector<int32_t> front_layer;      // index of the nearest present layer, -1 where none
  std::vector<float> layer_depth;        // layer-major (layer * pixels + pixel): window depth in
                                         // [0, 1] of the layer's nearest fragment, 1 where none
  std::size_t fragments = 0;             // with diagnostics: total fragments (sum of fragment_count)
};

// the weight of layer `layer` by the Rule: d highlighted among k, v_alpha in [0, 1]
float layer_weight(bool highlighted, std::size_t highlighted_count, std::size_t layer_count, float v_alpha);

// renders the layers. Refuses (before any work) non-finite vertices, matrices or factors,
// bad sizes, bad images, more than max_render_layers layers, with messages naming the layer,
// material and argument. Returns Status::cancelled() when progress->cancel is set. `out` is
// replaced; its pixel buffer is reused (a caller rendering again into the same result, as a
// viewport does, allocates nothing new for it), and it is left empty when the render fails.
Status render(const std::vector<LayerView>& layers, const RenderSettings& settings, RenderResult& out,
              Progress* progress = nullptr);

// writes a render (sRGB straight-alpha RGBA, bottom row first) as PNG (8 bits) or EXR (half,
// converted to linear as EXR viewers expect), chosen by the path's extension
Status write_render_image(const std::string& path, const float* rgba, int width, int height);

}  // namespace strata

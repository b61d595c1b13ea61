// Strata core: Reflectance Transformation Imaging (RTI) — reading, relighting, derived maps.
//
// An RTI stores, per pixel, the coefficients of a function of the light direction: the
// biquadratic of a PTM (Malzbender et al. 2001) or a hemispherical-harmonics (HSH) expansion.
// Readers (our own, from the public format descriptions):
//   read_ptm       PTM 1.2 / 1.1 files: PTM_FORMAT_RGB, PTM_FORMAT_LRGB, PTM_FORMAT_LUM
//                  (the JPEG/JPEG-LS/LUT variants are refused as unsupported variants)
//   read_hsh       HSH .rti files as RTIBuilder writes them (#HSH1.2, 2nd and 3rd order)
//   read_relight   the relight web format: a folder with info.json + plane_<i>.jpg (or .png)
//                  (types "ptm" and "hsh", colour spaces "rgb" and "lrgb")
//   read_rti       any of the three, chosen by the file's first bytes / a folder
// Every size is checked against the file and an absolute limit before allocating.
//
// Conventions (all formats are converted to these on reading):
//   - pixels bottom row first, like Blender's Image.pixels (PTM and HSH store rows bottom-up;
//     relight's JPEG planes are top-down and are flipped)
//   - light direction (lx, ly, lz): unit vector in the image frame, +x to the image's right,
//     +y to its top, +z out of the image towards the camera; lz >= 0
//   - coefficients are floats, scaled so that evaluating them gives intensities in [0, 1]
//     for a light of unit strength (1.0 = a byte value of 255 in the source)
//   - PTM terms in the PTM file order: lu^2, lv^2, lu*lv, lu, lv, 1 (lu = lx, lv = ly)
//   - HSH terms in RTIViewer's order (4 terms: 2nd order, 9 terms: 3rd order)
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "strata/limits.hpp"
#include "strata/mesh.hpp"
#include "strata/progress.hpp"
#include "strata/status.hpp"

namespace strata {

enum class RtiBasis { ptm, hsh };
// rgb: one function per colour channel; lrgb: one luminance function times a per-pixel colour;
// lum: one luminance function (grey)
enum class RtiColor { rgb, lrgb, lum };

struct Rti {
  int width = 0, height = 0;
  RtiBasis basis = RtiBasis::ptm;
  RtiColor color = RtiColor::lrgb;
  int terms = 6;  // 6 for PTM; 4 or 9 for HSH
  // per pixel, bottom row first: rgb -> 3 * terms (all red terms, then green, then blue);
  // lrgb and lum -> terms (the luminance function)
  std::vector<float> coefficients;
  // lrgb only: 3 per pixel, the colour the luminance multiplies, in [0, 1]
  std::vector<float> rgb;
  std::string format;  // what was read, for messages and the panel, e.g. "PTM_FORMAT_LRGB"

  std::size_t pixel_count() const { return static_cast<std::size_t>(width) * static_cast<std::size_t>(height); }
  int functions() const { return color == RtiColor::rgb ? 3 : 1; }  // functions per pixel
  int stride() const { return functions() * terms; }                 // floats per pixel
  const float* pixel(std::size_t index) const { return coefficients.data() + index * stride(); }
  // checks sizes and term counts (what every function below assumes)
  Status validate() const;
};


Status read_ptm(const std::string& path, Rti& out);
Status read_hsh(const std::string& path, Rti& out);
Status read_relight(const std::string& folder_or_info_json, Rti& out);
// .ptm -> read_ptm, "#HSH" header -> read_hsh, a folder or info.json -> read_relight
Status read_rti(const std::string& path, Rti& out);

// --- writers (the tests' synthetic data, and a way to hand our RTIs to other viewers)

// PTM 1.2 RAW (PTM_FORMAT_RGB for rgb, PTM_FORMAT_LRGB for lrgb, PTM_FORMAT_LUM for lum);
// coefficients are quantised to bytes with the per-term scale/bias the format has
Status write_ptm(const std::string& path, const Rti& rti);
// HSH 1.2 (RTIBuilder's layout), rgb only
Status write_hsh(const std::string& path, const Rti& rti);
// relight folder: info.json + plane_<i>.<ext>; `image_format` "jpg" (quality 100) or "png"
Status write_relight(const std::string& folder, const Rti& rti, const std::string& image_format = "jpg");

// --- evaluation (rti_eval.cpp; the GLSL twin is shaders/strata_rti_lib.glsl)

// basis weights for a light direction: `weights` gets rti.terms values; the direction is
// normalised and its z clamped to >= 0 (a light from below the surface lights like a grazing one)
void rti_weights(RtiBasis basis, int terms, const float light[3], float* weights);

// colour of one pixel under a light (linear, not clamped)
void rti_evaluate(const Rti& rti, std::size_t pixel, const float light[3], float rgb_out[3]);

enum class RelightMode {
  standard,              // the RTI's colour for the light
  specular_enhancement,  // kd * colour + ks * (n.h)^exponent (Malzbender's specular enhancement)
  diffuse_gain,          // C(n) + gain * (C(l) - C(n)): sharper relief, same peak (Malzbender)
  normals,               // the surface normals in false colour, (n + 1) / 2
};

struct RelightParams {
  RelightMode mode = RelightMode::standard;
  std::array<float, 3> light{0.0f, 0.0f, 1.0f};
  float kd = 0.6f, ks = 0.5f, exponent = 40.0f;  // specular enhancement
  float gain = 4.0f;                              // diffuse gain (>= 0; 1 = unchanged)
};

// what relighting needs besides the coefficients, computed once per light (rti_relight_setup):
// the basis weights of the light and the Blinn half vector between it and the viewer, who looks
// straight down the image's +z axis as in RTI viewers
struct RtiRelightSetup {
  RtiBasis basis = RtiBasis::ptm;
  RtiColor color = RtiColor::lrgb;
  int terms = 6;
  RelightParams params;
  float weights[9] = {};  // rti_weights(basis, terms, params.light)
  float half[3] = {0.0f, 0.0f, 1.0f};
};
RtiRelightSetup rti_relight_setup(RtiBasis basis, RtiColor color, int terms, const RelightParams& params);

// the colour of one RTI sample in the setup's mode, clamped to [0, 1] (the RTI's values as
// stored, display-referred like the images it was fitted to). `coefficients`: the sample's
// functions() * terms values (Rti::pixel layout); `rgb`: its lrgb colour (ignored otherwise);
// `normal`: its unit normal in the image frame (read only by the modes that need one).
// rti_relight (per RTI pixel) and the renderer (per fragment, native/src/render/rti_shade.cpp) both use it.
void rti_shade_sample(const RtiRelightSetup& setup, const float* coefficients, const float* rgb,
                      const float normal[3], float rgb_out[3]);

// the normal of one pixel: the light direction of maximum luminance. PTM: the maximum of the
// biquadratic (closed form); where that is no maximum or lies outside the unit disc, the
// maximum on the unit circle (a grazing normal, z = 0). HSH: a search over the hemisphere.
std::array<float, 3> rti_pixel_normal(const Rti& rti, std::size_t pixel);

// relit image, float32 RGBA (alpha 1), bottom row first, values clamped to [0, 1]
Status rti_relight(const Rti& rti, const RelightParams& params, std::vector<float>& rgba_out,
                   Progress* progress = nullptr);
// per-pixel normals (3 floats each, unit, image frame) and albedo (3 floats each: the colour lit
// from the normal's direction, clamped to [0, 1])
Status rti_normals_albedo(const Rti& rti, std::vector<float>& normals_out, std::vector<float>& albedo_out,
                          Progress* progress = nullptr);

// --- baking into a layer's UV space (rti_bake.cpp)

enum class RtiMapping {
  uv,          // the RTI image is the layer's texture space: texel uv looks up RTI pixel uv
  projection,  // the RTI camera: world point -> projection * view -> RTI pixel
};

// A layer's per-texel coefficient maps (rti_bake with coefficients = true), so the renderers
// relight by sampling textures at the fragment's uv. Each texel holds rti_texel_floats values:
//   [0, stride)            the RTI's coefficients (Rti::pixel layout), bilinear from the RTI
//   lrgb: 3 more           the colour the luminance multiplies
//   3 more                 the unit RTI normal in the RTI frame; (0, 0, 0) where the RTI does not
//                          see the texel (empty: the renderers shade it normally)
// stored three values per RGBA plane (alpha 1, so nothing premultiplies them), value k of a
// texel in plane k / 3, channel k % 3.
int rti_texel_floats(RtiColor color, int terms);
inline int rti_coefficient_planes(RtiColor color, int terms) { return (rti_texel_floats(color, terms) + 2) / 3; }

struct RtiBakeOptions {
  RtiMapping mapping = RtiMapping::uv;
  int width = 1024, height = 1024;  // the baked maps' size
  // projection only: row-major 4x4 matrices, as Blender's Matrix rows: view = the camera's
  // matrix_world inverted, projection = camera.calc_matrix_camera(...) for the RTI's aspect
  std::array<float, 16> view{}, projection{};
  int dilate = 2;  // texels grown past each island's border (against seams when mipmapping)
  bool coefficients = false;  // also resample the coefficients into UV space (RtiBakeResult::coefficient_rgba)
};

struct RtiBakeResult {
  int width = 0, height = 0;
  std::vector<float> normal_rgba;  // tangent-space normal map, (n + 1) / 2, bottom row first
  std::vector<float> albedo_rgba;  // base colour (the RTI's linear values as stored), alpha = coverage
  std::size_t texels_covered = 0;  // texels that got an RTI sample (before dilation)
  std::size_t texels_in_uv = 0;    // texels inside the layer's UV triangles
  // with RtiBakeOptions::coefficients: coefficient_planes RGBA planes of width * height texels,
  // plane after plane (layout at rti_texel_floats)
  int coefficient_planes = 0;
  std::vector<float> coefficient_rgba;
};

// Bakes the RTI's normals and albedo into the layer's UV space. `mesh` needs UVs; normals and
// tangents are used when present (else per-triangle frames from positions and UVs). Texels the
// RTI does not see (outside its frame, facing away, or hidden by nearer geometry in projection)
// keep a flat normal (0.5, 0.5, 1) and alpha 0 in the albedo.
Status rti_bake(const Rti& rti, const MeshView& mesh, const RtiBakeOptions& options, RtiBakeResult& out,
                Progress* progress = nullptr);

}  // namespace strata

// Strata core: rewriting a layer's base-colour texture for a transparent print (paper §3.3).
//
// Rule (ARCHITECTURE.md §5): for each inside triangle its UVs map to texel space with
// p = uv * (w, h), v measured from the bottom row (as Blender stores images); every texel whose
// closed square overlaps the closed triangle (edges included) becomes (255, 255, 255, 0).
// A texel whose *centre* is covered both by an inside and by an outside triangle is a conflict
// (overlapping or mirrored UVs: rewriting would punch a hole where no window is). A layer with
// conflicts keeps its texture untouched and instead gets a reserved transparent strip added on
// top of the image: inside triangles are mapped into it and the other UVs are rescaled so they
// sample exactly the texels they sampled before. A layer without a texture gets a small
// generated one (one opaque tile per material colour + a transparent tile).
//
// Centre coverage uses a tie rule computed on canonically ordered edges, so a centre on an
// edge shared by two triangles belongs to exactly one of them: a clip line passing through
// texel centres is not a conflict. UVs outside [0, 1] repeat (texel indices wrap).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "strata/image.hpp"
#include "strata/progress.hpp"
#include "strata/status.hpp"

namespace strata {

// how the float values of a source image are encoded
enum class SourceEncoding {
  srgb,    // Blender's Image.pixels of an sRGB byte image: the stored bytes / 255
  linear,  // scene-linear floats (float images, "Linear", "Non-Color"): encoded to sRGB bytes
};

// float RGBA (bottom row first) -> 8-bit RGBA. `force_opaque` sets alpha to 255 (the base
// colour's alpha is usually not the print's transparency); `non_opaque` counts texels whose
// alpha was below 1. Non-finite values become 0.
Status convert_to_rgba8(const ImageView& source, SourceEncoding encoding, bool force_opaque, ImageRGBA8& out,
                        std::size_t* non_opaque = nullptr);

// a linear RGB(A) colour (a Principled BSDF default value) as sRGB bytes
std::array<uint8_t, 4> linear_to_srgb8(const float rgba[4]);

struct TextureRewriteStats {
  std::size_t inside_triangles = 0;
  std::size_t texels_rewritten = 0;   // texels set to (255,255,255,0) in place
  std::size_t conflict_texels = 0;    // centres covered by inside and outside triangles
  bool tile_fallback = false;         // inside triangles mapped to the added transparent strip
  bool generated = false;             // the layer had no texture
  bool uvs_outside_unit_square = false;  // some UV outside [0, 1] (repeats; see the fallback note)
};

// the strip added by the fallback on top of the image: two rows repeating the top row (so
// filtering at v = 1 stays opaque), four transparent rows (inside UVs go to their centre), and
// two rows repeating the bottom row (a repeating sampler at v = 0 wraps to them)
constexpr int fallback_gutter_rows = 2;
constexpr int fallback_transparent_rows = 4;
constexpr int fallback_strip_rows = 2 * fallback_gutter_rows + fallback_transparent_rows;

// rewrites `image` (8-bit RGBA, bottom row first) for the triangles of a clipped layer.
// corner_uvs: 6 floats per triangle; inside: 1 per triangle (non-zero = inside a window).
// On return `out_uvs` holds the UVs to write (equal to corner_uvs unless the fallback was
// used); `image` may have grown by the fallback strip. Refuses non-finite UVs.
Status rewrite_texture(ImageRGBA8& image, const float* corner_uvs, const uint64_t* inside, std::size_t triangle_count,
                       std::vector<float>& out_uvs, TextureRewriteStats& stats, Progress* progress = nullptr);

// the texture of a layer without one: tile m (4x4 texels) has colours[m], the last tile is
// transparent. tri_materials (may be null) picks the tile of outside triangles; inside ones
// use the transparent tile. Fills `out_uvs` (6 per triangle).
Status generate_texture(const std::vector<std::array<uint8_t, 4>>& colours, const int32_t* tri_materials,
                        const uint64_t* inside, std::size_t triangle_count, ImageRGBA8& image,
                        std::vector<float>& out_uvs, TextureRewriteStats& stats);

// texels overlapped by a closed triangle (given in texel space), wrapped into [0,w)x[0,h):
// exposed for tests and for checks of the fallback
void for_each_overlapped_texel(const double p[3][2], int width, int height, const std::function<void(int, int)>& f);

}  // namespace strata

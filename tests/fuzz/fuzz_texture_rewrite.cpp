// libFuzzer target: convert_to_rgba8 + rewrite_texture + generate_texture: image sizes (0, 1x1,
// odd), any float texel values (NaN, Inf) or 8-bit sources, UVs out of range or non-finite, inside
// flags.
#include <array>

#include "fuzz_common.hpp"
#include "strata/texture_rewrite.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider fdp(data, size);
  const int width = fdp.ConsumeIntegralInRange<int>(-1, 40);
  const int height = fdp.ConsumeIntegralInRange<int>(-1, 40);
  const std::size_t triangles = fdp.ConsumeIntegralInRange<std::size_t>(0, 48);
  const bool linear = fdp.ConsumeBool(), opaque = fdp.ConsumeBool();
  std::vector<float> uvs(triangles * 6);
  for (auto& uv : uvs) {
    // UVs mostly in [-2, 3] (repeats), sometimes raw floats (NaN, 1e30)
    uv = fdp.ConsumeIntegralInRange<int>(0, 15) == 0 ? strata_fuzz::any_float(fdp)
                                                     : fdp.ConsumeFloatingPointInRange<float>(-2.0f, 3.0f);
  }
  std::vector<uint64_t> inside(triangles);
  for (auto& f : inside) f = fdp.ConsumeIntegral<uint8_t>() & 3;
  std::vector<int32_t> materials = strata_fuzz::indices(fdp, triangles, 3);
  const std::size_t texels = width > 0 && height > 0 ? std::size_t(width) * height : 0;
  const bool as_bytes = fdp.ConsumeBool();  // an 8-bit source given as its bytes
  std::vector<float> rgba = strata_fuzz::floats(fdp, as_bytes ? 0 : texels * 4);
  std::vector<uint8_t> bytes = fdp.ConsumeBytes<uint8_t>(as_bytes ? texels * 4 : 0);
  bytes.resize(as_bytes ? texels * 4 : 0);

  strata::ImageView view{texels && !as_bytes ? rgba.data() : nullptr, width, height, !linear,
                         texels && as_bytes ? bytes.data() : nullptr};
  strata::ImageRGBA8 image;
  std::vector<float> out_uvs;
  strata::TextureRewriteStats stats;
  const strata::Status converted = strata::convert_to_rgba8(
      view, linear ? strata::SourceEncoding::linear : strata::SourceEncoding::srgb, opaque, image);
  if (converted.ok()) {
    const int w0 = image.width, h0 = image.height;
    const strata::Status rewritten = strata::rewrite_texture(image, uvs.data(), inside.data(), triangles, out_uvs, stats);
    if (rewritten.ok()) {
      if (out_uvs.size() != uvs.size()) __builtin_trap();
      if (image.width != w0 || image.pixels.size() != image.pixel_count_bytes()) __builtin_trap();
      if (!stats.tile_fallback && image.height != h0) __builtin_trap();
    }
  }
  std::vector<std::array<uint8_t, 4>> colours(fdp.ConsumeIntegralInRange<std::size_t>(0, 4), {200, 100, 50, 255});
  strata::ImageRGBA8 generated;
  strata::generate_texture(colours, fdp.ConsumeBool() ? materials.data() : nullptr, inside.data(), triangles,
                           generated, out_uvs, stats);
  return 0;
}

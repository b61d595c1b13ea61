// libFuzzer target: rti_bake (an RTI baked into a layer's UV space, by UVs or projected from a
// camera) on arbitrary RTIs (coefficients, sizes, bases), meshes, UVs and camera matrices.
#include "fuzz_common.hpp"
#include "strata/rti.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider fdp(data, size);
  strata::Rti rti;
  rti.width = fdp.ConsumeIntegralInRange<int>(0, 8);
  rti.height = fdp.ConsumeIntegralInRange<int>(0, 8);
  rti.basis = fdp.ConsumeBool() ? strata::RtiBasis::ptm : strata::RtiBasis::hsh;
  rti.color = static_cast<strata::RtiColor>(fdp.ConsumeIntegralInRange<int>(0, 2));
  rti.terms = rti.basis == strata::RtiBasis::ptm ? 6 : (fdp.ConsumeBool() ? 4 : 9);
  rti.coefficients = strata_fuzz::floats(fdp, rti.pixel_count() * std::size_t(rti.stride()));
  if (rti.color == strata::RtiColor::lrgb) rti.rgb = strata_fuzz::floats(fdp, rti.pixel_count() * 3);
  strata::RtiBakeOptions options;
  options.mapping = fdp.ConsumeBool() ? strata::RtiMapping::uv : strata::RtiMapping::projection;
  options.width = fdp.ConsumeIntegralInRange<int>(-1, 24);
  options.height = fdp.ConsumeIntegralInRange<int>(-1, 24);
  options.dilate = fdp.ConsumeIntegralInRange<int>(-1, 4);
  const float view[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, -3, 0, 0, 0, 1};
  const float proj[16] = {1.5f, 0, 0, 0, 0, 1.5f, 0, 0, 0, 0, -1.02f, -0.2f, 0, 0, -1, 0};
  const bool any_camera = fdp.ConsumeIntegralInRange<int>(0, 3) == 0;
  for (int k = 0; k < 16; ++k) {
    options.view[k] = any_camera ? strata_fuzz::any_float(fdp) : view[k];
    options.projection[k] = any_camera ? strata_fuzz::any_float(fdp) : proj[k];
  }
  strata_fuzz::FuzzMesh mesh;
  mesh.build(fdp, 24, 24);
  strata::RtiBakeResult out;
  if (strata::rti_bake(rti, mesh.view, options, out).ok()) {
    const std::size_t texels = std::size_t(out.width) * out.height;
    if (out.normal_rgba.size() != texels * 4 || out.albedo_rgba.size() != texels * 4) __builtin_trap();
  }
  return 0;
}

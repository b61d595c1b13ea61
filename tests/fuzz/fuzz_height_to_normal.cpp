// libFuzzer target: height_to_normal on arbitrary height maps (sizes, NaN heights, zero or
// non-finite texel sizes and strengths).
#include "fuzz_common.hpp"
#include "strata/height_to_normal.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider fdp(data, size);
  const int w = fdp.ConsumeIntegralInRange<int>(-1, 32), h = fdp.ConsumeIntegralInRange<int>(-1, 32);
  const double su = strata_fuzz::any_float(fdp), sv = strata_fuzz::any_float(fdp), strength = strata_fuzz::any_float(fdp);
  std::vector<float> heights = strata_fuzz::floats(fdp, w > 0 && h > 0 ? std::size_t(w) * h : 1);
  std::vector<float> rgba;
  if (strata::height_to_normal(heights.data(), w, h, su, sv, strength, rgba).ok()) {
    if (rgba.size() != std::size_t(w) * h * 4) __builtin_trap();
    for (float v : rgba)
      if (!(v >= 0.0f && v <= 1.0f)) __builtin_trap();  // a normal map has values in [0, 1]
  }
  return 0;
}

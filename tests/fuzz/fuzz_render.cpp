// libFuzzer target: the native renderer (both paths, every view and shading mode) on arbitrary
// layers, materials (texture sizes, channels, NaN texels and factors, float and 8-bit maps) and
// camera matrices.
#include "fuzz_common.hpp"
#include "strata/render.hpp"

namespace {

struct Map {
  std::vector<float> rgba;
  std::vector<uint8_t> bytes;
  strata::ImageView view;
  void build(FuzzedDataProvider& fdp) {
    if (!fdp.ConsumeBool()) return;  // no map
    const int w = fdp.ConsumeIntegralInRange<int>(-1, 6), h = fdp.ConsumeIntegralInRange<int>(-1, 6);
    const std::size_t values = w > 0 && h > 0 ? std::size_t(w) * h * 4 : 4;
    if (fdp.ConsumeBool()) {  // an 8-bit image given as its bytes
      bytes = fdp.ConsumeBytes<uint8_t>(values);
      bytes.resize(values);
      view = strata::ImageView{nullptr, w, h, fdp.ConsumeBool(), bytes.data()};
      return;
    }
    rgba = strata_fuzz::floats(fdp, values);
    view = strata::ImageView{rgba.data(), w, h, fdp.ConsumeBool()};
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider fdp(data, size);
  strata::RenderSettings s;
  s.width = fdp.ConsumeIntegralInRange<int>(-1, 24);
  s.height = fdp.ConsumeIntegralInRange<int>(-1, 24);
  s.mode = fdp.ConsumeBool() ? strata::ViewMode::layers : strata::ViewMode::alpha_blend;
  s.shading = static_cast<strata::ShadingMode>(fdp.ConsumeIntegralInRange<int>(0, 2));
  s.path = fdp.ConsumeBool() ? strata::RenderPath::per_layer : strata::RenderPath::abuffer;
  s.v_alpha = fdp.ConsumeBool() ? fdp.ConsumeFloatingPointInRange<float>(0.0f, 1.0f) : strata_fuzz::any_float(fdp);
  s.blend_opacity = fdp.ConsumeBool() ? -1.0f : strata_fuzz::any_float(fdp);
  s.diagnostics = fdp.ConsumeBool();
  s.threads = fdp.ConsumeIntegralInRange<int>(0, 2);
  // a camera looking at the unit cube most of the time, any matrix sometimes
  const float view[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, -3, 0, 0, 0, 1};
  const float proj[16] = {1.5f, 0, 0, 0, 0, 1.5f, 0, 0, 0, 0, -1.02f, -0.2f, 0, 0, -1, 0};
  const bool any_camera = fdp.ConsumeIntegralInRange<int>(0, 3) == 0;
  for (int k = 0; k < 16; ++k) {
    s.view[k] = any_camera ? strata_fuzz::any_float(fdp) : view[k];
    s.projection[k] = any_camera ? strata_fuzz::any_float(fdp) : proj[k];
  }

  const std::size_t layer_count = fdp.ConsumeIntegralInRange<std::size_t>(0, 3);
  std::vector<strata_fuzz::FuzzMesh> meshes(layer_count);
  std::vector<std::vector<Map>> maps(layer_count);
  std::vector<strata::LayerView> layers(layer_count);
  for (std::size_t i = 0; i < layer_count; ++i) {
    meshes[i].build(fdp, 24, 24);
    strata::LayerView& layer = layers[i];
    layer.mesh = meshes[i].view;
    layer.highlight = fdp.ConsumeBool();
    layer.has_tint = fdp.ConsumeBool();
    for (float& t : layer.tint) t = strata_fuzz::any_float(fdp);
    layer.tint_strength = strata_fuzz::any_float(fdp);
    const std::size_t material_count = fdp.ConsumeIntegralInRange<std::size_t>(0, 2);
    maps[i].resize(material_count * 5);
    for (std::size_t m = 0; m < material_count; ++m) {
      strata::MaterialView mat;
      Map* mm = &maps[i][m * 5];
      for (int k = 0; k < 5; ++k) mm[k].build(fdp);
      mat.base_color = mm[0].view;
      mat.normal = mm[1].view;
      mat.roughness = mm[2].view;
      mat.metallic = mm[3].view;
      mat.occlusion = mm[4].view;
      for (float& f : mat.base_color_factor) f = strata_fuzz::any_float(fdp);
      mat.normal_strength = strata_fuzz::any_float(fdp);
      mat.roughness_factor = strata_fuzz::any_float(fdp);
      mat.metallic_factor = strata_fuzz::any_float(fdp);
      mat.roughness_channel = fdp.ConsumeIntegralInRange<int>(-1, 4);
      mat.metallic_channel = fdp.ConsumeIntegralInRange<int>(-1, 4);
      mat.occlusion_channel = fdp.ConsumeIntegralInRange<int>(-1, 4);
      layer.materials.push_back(mat);
    }
  }
  strata::RenderResult out;
  const strata::Status status = strata::render(layers, s, out);
  if (status.ok()) {
    if (out.rgba.size() != std::size_t(s.width) * s.height * 4) __builtin_trap();
    for (float v : out.rgba)
      if (!(v >= 0.0f && v <= 1.0f)) __builtin_trap();  // every pixel a displayable value
  }
  return 0;
}

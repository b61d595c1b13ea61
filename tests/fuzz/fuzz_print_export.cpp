// libFuzzer target: the writers through their one entry point, export_print: arbitrary layers
// (meshes, base-colour images, names with any bytes), windows and options, writing STL, PNG,
// OBJ+MTL, 3MF and report.json into a scratch folder that is removed after each input. Checks
// the all-or-nothing rule: a failed export leaves no folder behind.
#include <filesystem>

#include "fuzz_common.hpp"
#include "strata/print_export.hpp"

namespace fs = std::filesystem;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider fdp(data, size);
  static const std::string root = [] {
    const char* dir = std::getenv("TMPDIR");
    return std::string(dir && *dir ? dir : "/tmp") + "/strata_fuzz_export_" + std::to_string(getpid());
  }();
  const std::size_t layer_count = fdp.ConsumeIntegralInRange<std::size_t>(0, 2);
  std::vector<strata_fuzz::FuzzMesh> meshes(layer_count);
  std::vector<std::vector<float>> images(layer_count);
  std::vector<strata::PrintLayerInput> layers(layer_count);
  for (std::size_t i = 0; i < layer_count; ++i) {
    strata::PrintLayerInput& in = layers[i];
    in.name = fdp.ConsumeRandomLengthString(12);
    in.layer_index = fdp.ConsumeIntegralInRange<int>(-1, 3);
    meshes[i].build(fdp, 24, 24);
    in.mesh = meshes[i].view;
    if (fdp.ConsumeBool()) {
      const int w = fdp.ConsumeIntegralInRange<int>(0, 8), h = fdp.ConsumeIntegralInRange<int>(0, 8);
      images[i] = strata_fuzz::floats(fdp, std::size_t(w) * h * 4);
      in.base_color = strata::ImageView{images[i].empty() ? nullptr : images[i].data(), w, h, true};
      in.encoding = fdp.ConsumeBool() ? strata::SourceEncoding::srgb : strata::SourceEncoding::linear;
    }
    for (float& f : in.base_color_factor) f = strata_fuzz::any_float(fdp);
    if (fdp.ConsumeBool()) in.material_names = {fdp.ConsumeRandomLengthString(8), fdp.ConsumeRandomLengthString(8)};
  }
  const std::size_t window_count = fdp.ConsumeIntegralInRange<std::size_t>(0, 2);
  std::vector<float> matrices(window_count * 16);
  for (std::size_t w = 0; w < window_count; ++w) {
    float* m = matrices.data() + w * 16;
    for (int k = 0; k < 12; ++k) m[k] = fdp.ConsumeFloatingPointInRange<float>(-2.0f, 2.0f);
    m[12] = m[13] = m[14] = 0.0f;
    m[15] = 1.0f;
  }
  std::vector<std::string> names;
  if (fdp.ConsumeBool()) names.push_back(fdp.ConsumeRandomLengthString(8));

  strata::PrintExportOptions options;
  options.directory = root + "/out";
  if (fdp.ConsumeBool()) options.basename = fdp.ConsumeRandomLengthString(10);
  options.inset = fdp.ConsumeBool() ? 0.0 : double(strata_fuzz::any_float(fdp));
  options.unit_scale_mm = fdp.ConsumeBool() ? 1000.0 : double(strata_fuzz::any_float(fdp));
  const uint8_t formats = fdp.ConsumeIntegral<uint8_t>();
  options.write_stl = formats & 1;
  options.write_png = formats & 2;
  options.write_obj = formats & 4;
  options.write_3mf = (formats & 24) == 24;  // a quarter of the runs: the 3MF is the largest file
  options.require_closed = fdp.ConsumeBool();
  options.keep_source_alpha = fdp.ConsumeBool();
  options.png_compression = fdp.ConsumeIntegralInRange<int>(-1, 10);
  options.threads = 1;

  std::error_code ec;
  fs::remove_all(root, ec);
  fs::create_directories(root, ec);
  strata::PrintReport report;
  const strata::Status status = strata::export_print(layers, matrices.data(), window_count, names, options, report);
  if (!status.ok() && fs::exists(options.directory, ec)) __builtin_trap();  // no partial output
  if (status.ok()) {
    for (const std::string& f : report.files)
      if (!fs::exists(fs::path(options.directory) / f, ec)) __builtin_trap();  // every reported file is there
  }
  fs::remove_all(root, ec);
  return 0;
}
